//! MCAP writer for outputs: frames as foxglove images, and any JSON message with its schema,
//! so runs and results open in Foxglove. The file appears only when [`McapWriter::finish`] ran.

use crate::error::IngestError;
use crate::foxglove::{self, CompressedImage, RawImage, Time};
use crate::frame::{Frame, Pixels};
use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// How frames are stored on an image channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageEncoding {
    /// `foxglove.RawImage`, `mono8` or `mono16` (little-endian).
    Raw,
    /// `foxglove.CompressedImage` with a PNG payload (lossless, 8 or 16 bit).
    Png,
}

#[derive(Clone, Copy, Debug)]
pub struct Channel {
    id: u16,
    encoding: Option<ImageEncoding>,
}

/// Chunk size: about one 512x512 frame, so a recording cut short loses at most one chunk.
const CHUNK_BYTES: u64 = 256 * 1024;

pub struct McapWriter {
    writer: mcap::Writer<BufWriter<tempfile::NamedTempFile>>,
    path: PathBuf,
    sequence: u32,
}

impl McapWriter {
    pub fn create(path: &Path) -> Result<McapWriter, IngestError> {
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir).map_err(|e| IngestError::io(dir, e))?;
        let tmp = tempfile::Builder::new().prefix(".partial-").suffix(".mcap").tempfile_in(dir).map_err(|e| IngestError::io(dir, e))?;
        let writer = mcap::WriteOptions::new()
            .profile("")
            .library(concat!("sandswim ", env!("CARGO_PKG_VERSION")))
            .chunk_size(Some(CHUNK_BYTES))
            // Noisy x-ray frames barely compress; zstd would cost more time than it saves bytes.
            .compression(None)
            .create(BufWriter::new(tmp))
            .map_err(|e| write_err(path, e))?;
        Ok(McapWriter { writer, path: path.to_owned(), sequence: 0 })
    }

    /// Adds a foxglove image channel on `topic`.
    pub fn add_image_channel(&mut self, topic: &str, encoding: ImageEncoding) -> Result<Channel, IngestError> {
        let (name, schema) = match encoding {
            ImageEncoding::Raw => (foxglove::RAW_IMAGE, foxglove::raw_image_schema()),
            ImageEncoding::Png => (foxglove::COMPRESSED_IMAGE, foxglove::compressed_image_schema()),
        };
        let mut ch = self.add_json_channel(topic, name, schema)?;
        ch.encoding = Some(encoding);
        Ok(ch)
    }

    /// Adds a channel of JSON messages described by a JSON Schema.
    pub fn add_json_channel(&mut self, topic: &str, schema_name: &str, json_schema: &str) -> Result<Channel, IngestError> {
        let schema = self.writer.add_schema(schema_name, "jsonschema", json_schema.as_bytes()).map_err(|e| write_err(&self.path, e))?;
        let id = self.writer.add_channel(schema, topic, "json", &BTreeMap::new()).map_err(|e| write_err(&self.path, e))?;
        Ok(Channel { id, encoding: None })
    }

    /// Writes one message (already JSON) at time `t_s` (seconds).
    pub fn write_json(&mut self, channel: Channel, t_s: f64, json: &[u8]) -> Result<(), IngestError> {
        let t = seconds_to_nanos(t_s);
        let header = mcap::records::MessageHeader { channel_id: channel.id, sequence: self.sequence, log_time: t, publish_time: t };
        self.sequence += 1;
        self.writer.write_to_known_channel(&header, json).map_err(|e| write_err(&self.path, e))
    }

    /// Writes a frame on an image channel, stamped with the frame's time.
    pub fn write_frame(&mut self, channel: Channel, frame: &Frame) -> Result<(), IngestError> {
        let timestamp = Time::from_nanos(seconds_to_nanos(frame.t_s));
        let json = match channel.encoding {
            Some(ImageEncoding::Raw) => {
                let (encoding, step, data) = match &frame.pixels {
                    Pixels::Gray8(p) => ("mono8", frame.width, p.clone()),
                    Pixels::Gray16(p) => ("mono16", frame.width * 2, p.iter().flat_map(|v| v.to_le_bytes()).collect()),
                };
                let msg = RawImage {
                    timestamp,
                    frame_id: "camera".into(),
                    width: frame.width,
                    height: frame.height,
                    encoding: encoding.into(),
                    step,
                    data,
                };
                serde_json::to_vec(&msg)
            }
            Some(ImageEncoding::Png) => {
                let data = encode_png(frame).map_err(|m| IngestError::Write { path: self.path.clone(), message: m.to_string() })?;
                serde_json::to_vec(&CompressedImage { timestamp, frame_id: "camera".into(), data, format: "png".into() })
            }
            None => {
                return Err(IngestError::Write {
                    path: self.path.clone(),
                    message: "write_frame on a channel that is not an image channel".into(),
                })
            }
        }
        .map_err(|e| IngestError::Write { path: self.path.clone(), message: e.to_string() })?;
        self.write_json(channel, frame.t_s, &json)
    }

    /// Writes the summary and footer and moves the file into place.
    pub fn finish(mut self) -> Result<(), IngestError> {
        self.writer.finish().map_err(|e| write_err(&self.path, e))?;
        let tmp = self.writer.into_inner().into_inner().map_err(|e| IngestError::io(&self.path, e.into_error()))?;
        sandswim_core::atomic_file::publish(tmp, &self.path).map_err(IngestError::from)
    }
}

fn write_err(path: &Path, e: mcap::McapError) -> IngestError {
    IngestError::Write { path: path.to_owned(), message: e.to_string() }
}

fn seconds_to_nanos(t_s: f64) -> u64 {
    (t_s.max(0.0) * 1e9).round() as u64
}

/// Lossless PNG bytes of a frame (8 or 16 bit grayscale).
pub fn encode_png(frame: &Frame) -> Result<Vec<u8>, crate::FrameError> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    let enc = image::codecs::png::PngEncoder::new_with_quality(
        &mut out,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Sub,
    );
    match &frame.pixels {
        Pixels::Gray8(p) => enc.write_image(p, frame.width, frame.height, image::ExtendedColorType::L8),
        Pixels::Gray16(p) => {
            // PngEncoder takes native-endian 16-bit samples and writes them big-endian.
            let ne: Vec<u8> = p.iter().flat_map(|v| v.to_ne_bytes()).collect();
            enc.write_image(&ne, frame.width, frame.height, image::ExtendedColorType::L16)
        }
    }
    .map_err(|e| e.to_string())?;
    Ok(out)
}
