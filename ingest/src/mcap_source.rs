//! MCAP source: `foxglove.RawImage` / `foxglove.CompressedImage` messages in JSON encoding.
//!
//! The file is memory-mapped and read message by message, so memory stays bounded by the page
//! cache, not the recording's length. The image channel is the one named by `topic`, or the only
//! image channel in the file.

use crate::error::IngestError;
use crate::foxglove::{self, CompressedImage, RawImage};
use crate::frame::Frame;
use crate::frame_source::{FrameFault, FrameSource};
use crate::image_sequence::decode_image_bytes;
use std::path::{Path, PathBuf};

pub struct McapSource {
    // Field order matters: `stream` borrows the mapping and must be dropped before `_map`.
    stream: mcap::MessageStream<'static>,
    _map: memmap2::Mmap,
    path: PathBuf,
    topic: Option<String>,
    channel: Option<u16>,
    declared: Option<usize>,
    truncated: bool,
    done: bool,
    next_index: usize,
    /// Capture stamp and log time of the first frame (ns).
    origin: Option<(u64, u64)>,
    clock: Option<Clock>,
    fps: f64,
    notes: Vec<String>,
}

/// Where frame times come from: the messages' own capture stamps, else their log times, else
/// fps — whichever first advances between the first two frames.
#[derive(Clone, Copy)]
enum Clock {
    Stamp,
    LogTime,
    Fps,
}

fn is_image_schema(ch: &mcap::Channel) -> bool {
    ch.schema.as_ref().is_some_and(|s| s.name == foxglove::RAW_IMAGE || s.name == foxglove::COMPRESSED_IMAGE)
}

impl McapSource {
    pub fn open(path: &Path, topic: Option<&str>, fps: f64) -> Result<McapSource, IngestError> {
        let file = std::fs::File::open(path).map_err(|e| IngestError::io(path, e))?;
        // SAFETY: the file is opened read-only; sandswim never writes to an input while reading it.
        let map = unsafe { memmap2::Mmap::map(&file) }.map_err(|e| IngestError::io(path, e))?;
        if map.len() < mcap::MAGIC.len() || !map.starts_with(mcap::MAGIC) {
            return Err(IngestError::source(path, "not an MCAP file (the file does not start with the MCAP magic bytes)"));
        }
        let truncated = !map.ends_with(mcap::MAGIC) || map.len() < 2 * mcap::MAGIC.len();
        let mut notes = Vec::new();
        let (mut channel, mut declared) = (None, None);
        if !truncated {
            if let Ok(Some(summary)) = mcap::Summary::read(&map) {
                let images: Vec<_> = summary.channels.values().filter(|c| is_image_schema(c)).collect();
                let topics = || images.iter().map(|c| c.topic.as_str()).collect::<Vec<_>>().join(", ");
                let chosen = match topic {
                    Some(t) => match summary.channels.values().find(|c| c.topic == t) {
                        Some(c) if is_image_schema(c) => c.clone(),
                        Some(_) => {
                            return Err(IngestError::source(
                                path,
                                format!(
                                    "topic `{t}` is not a foxglove.RawImage or foxglove.CompressedImage channel (image topics: {})",
                                    topics()
                                ),
                            ))
                        }
                        None => return Err(IngestError::source(path, format!("no topic `{t}` (image topics: {})", topics()))),
                    },
                    None => match images.as_slice() {
                        [] => return Err(IngestError::source(path, "no foxglove.RawImage or foxglove.CompressedImage channel")),
                        [one] => (*one).clone(),
                        _ => {
                            return Err(IngestError::source(
                                path,
                                format!("several image channels ({}): set `topic` in run.toml", topics()),
                            ))
                        }
                    },
                };
                if chosen.message_encoding != "json" {
                    return Err(IngestError::source(
                        path,
                        format!("topic `{}` has message encoding `{}`; expected json", chosen.topic, chosen.message_encoding),
                    ));
                }
                declared = summary.stats.as_ref().and_then(|s| s.channel_message_counts.get(&chosen.id)).map(|&n| n as usize);
                channel = Some(chosen.id);
            }
        } else {
            notes.push("the MCAP file is truncated (no closing magic); frames up to the cut are read".to_string());
        }
        let options = if truncated { mcap::read::Options::IgnoreEndMagic.into() } else { enumset::EnumSet::empty() };
        // SAFETY: the mapping lives in `_map`, declared after `stream`, so it outlives every borrow.
        let bytes: &'static [u8] = unsafe { std::slice::from_raw_parts(map.as_ptr(), map.len()) };
        let stream = mcap::MessageStream::new_with_options(bytes, options)
            .map_err(|e| IngestError::source(path, format!("not a readable MCAP file: {e}")))?;
        Ok(McapSource {
            stream,
            _map: map,
            path: path.to_owned(),
            topic: topic.map(str::to_owned),
            channel,
            declared,
            truncated,
            done: false,
            next_index: 0,
            origin: None,
            clock: None,
            fps,
            notes,
        })
    }

    fn wanted(&mut self, ch: &mcap::Channel) -> bool {
        match self.channel {
            Some(id) => id == ch.id,
            None => {
                let ok = is_image_schema(ch) && self.topic.as_ref().is_none_or(|t| *t == ch.topic);
                if ok {
                    self.channel = Some(ch.id);
                }
                ok
            }
        }
    }

    fn decode(&mut self, msg: &mcap::Message, index: usize) -> Result<Frame, crate::FrameError> {
        let schema = msg.channel.schema.as_ref().map(|s| s.name.as_str()).unwrap_or("");
        let (stamp, width, height, pixels) = if schema == foxglove::RAW_IMAGE {
            let img: foxglove::RawImageRef = serde_json::from_slice(&msg.data).map_err(|e| format!("bad foxglove.RawImage JSON: {e}"))?;
            let img: RawImage = img.into_raw()?;
            (img.timestamp.nanos(), img.width, img.height, foxglove::raw_to_gray(&img)?)
        } else {
            let img: CompressedImage = serde_json::from_slice(&msg.data).map_err(|e| format!("bad foxglove.CompressedImage JSON: {e}"))?;
            let (w, h, p) = decode_image_bytes(&img.data).map_err(|e| format!("{} payload: {e}", img.format))?;
            (img.timestamp.nanos(), w, h, p)
        };
        let (stamp0, log0) = *self.origin.get_or_insert((stamp, msg.log_time));
        let t_s = if index == 0 {
            0.0
        } else {
            let clock = *self.clock.get_or_insert(if stamp != stamp0 {
                Clock::Stamp
            } else if msg.log_time != log0 {
                Clock::LogTime
            } else {
                Clock::Fps
            });
            match clock {
                Clock::Stamp => (stamp as f64 - stamp0 as f64) * 1e-9,
                Clock::LogTime => (msg.log_time as f64 - log0 as f64) * 1e-9,
                Clock::Fps => index as f64 / self.fps,
            }
        };
        Ok(Frame { index, t_s, width, height, pixels })
    }
}

impl FrameSource for McapSource {
    fn len_hint(&self) -> Option<usize> {
        self.declared
    }

    fn notes(&self) -> Vec<String> {
        self.notes.clone()
    }

    fn next_frame(&mut self) -> Option<Result<Frame, FrameFault>> {
        if self.done {
            return None;
        }
        loop {
            match self.stream.next() {
                Some(Ok(msg)) => {
                    if !self.wanted(&msg.channel) {
                        continue;
                    }
                    let index = self.next_index;
                    self.next_index += 1;
                    return Some(self.decode(&msg, index).map_err(|message| FrameFault {
                        file: self.path.clone(),
                        index,
                        message: message.to_string(),
                        fatal: false,
                    }));
                }
                Some(Err(e)) => {
                    self.done = true;
                    return Some(Err(FrameFault {
                        file: self.path.clone(),
                        index: self.next_index,
                        message: format!("MCAP unreadable from here on ({e}); {} frames read before", self.next_index),
                        fatal: true,
                    }));
                }
                None => {
                    self.done = true;
                    if self.truncated {
                        return Some(Err(FrameFault {
                            file: self.path.clone(),
                            index: self.next_index,
                            message: format!("MCAP truncated: file ends without its closing magic after {} frames", self.next_index),
                            fatal: true,
                        }));
                    }
                    if self.channel.is_none() {
                        self.notes.push("no foxglove.RawImage or foxglove.CompressedImage messages found".into());
                    }
                    return None;
                }
            }
        }
    }
}
