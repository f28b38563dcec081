//! Writing run folders: frames in any supported format plus `run.toml`. The `run.toml` is written
//! last, so a folder whose writing was interrupted is never taken for a run.

use crate::error::IngestError;
use crate::frame::{Frame, Pixels};
use crate::mcap_writer::{encode_png, Channel, ImageEncoding, McapWriter};
use std::path::{Path, PathBuf};

/// How a written run stores its frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameFormat {
    Png,
    Tiff,
    Bmp,
    /// Lossy (quality 95); not for round trips.
    Jpeg,
    /// Uncompressed 8-bit gray AVI (`Y800`), as high-speed cameras save.
    AviRaw,
    /// AVI with the lossless FFV1 codec (8-bit only).
    AviFfv1,
    /// AVI with Motion-JPEG, as many lab cameras write (lossy, 8-bit only).
    AviMjpg,
    /// MCAP with `foxglove.RawImage`.
    McapRaw,
    /// MCAP with `foxglove.CompressedImage` PNG payloads.
    McapPng,
}

impl FrameFormat {
    pub const ALL: [FrameFormat; 9] = [
        FrameFormat::Png,
        FrameFormat::Tiff,
        FrameFormat::Bmp,
        FrameFormat::Jpeg,
        FrameFormat::AviRaw,
        FrameFormat::AviFfv1,
        FrameFormat::AviMjpg,
        FrameFormat::McapRaw,
        FrameFormat::McapPng,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FrameFormat::Png => "png",
            FrameFormat::Tiff => "tiff",
            FrameFormat::Bmp => "bmp",
            FrameFormat::Jpeg => "jpeg",
            FrameFormat::AviRaw => "avi-raw",
            FrameFormat::AviFfv1 => "avi-ffv1",
            FrameFormat::AviMjpg => "avi-mjpg",
            FrameFormat::McapRaw => "mcap-raw",
            FrameFormat::McapPng => "mcap-png",
        }
    }

    pub fn parse(s: &str) -> Option<FrameFormat> {
        FrameFormat::ALL.into_iter().find(|f| f.name() == s)
    }

    /// Whether frames read back are identical to those written.
    pub fn lossless(self) -> bool {
        !matches!(self, FrameFormat::Jpeg | FrameFormat::AviMjpg)
    }
}

/// Encodes frames as video, for the formats that store a run's frames in one video file (the
/// AVI formats). `sandswim-ingest` has one (`OpenCvVideo`, through OpenCV); this crate has none,
/// so that what only writes images and MCAP does not link a video library.
pub trait VideoEncoder: Sync {
    /// Opens `path` for frames of `width`×`height` px at `fps` in `format`.
    fn open(&self, path: &Path, format: FrameFormat, fps: f64, width: u32, height: u32) -> Result<Box<dyn VideoTrack>, IngestError>;
}

/// One video being written.
pub trait VideoTrack {
    /// Appends a frame (of the size the video was opened for).
    fn write(&mut self, frame: &Frame) -> Result<(), IngestError>;
    /// Closes the video.
    fn finish(self: Box<Self>) -> Result<(), IngestError>;
}

enum Sink {
    Images {
        dir: PathBuf,
        ext: &'static str,
        format: image::ImageFormat,
    },
    /// The video is opened on the first frame, when the size is known.
    Video {
        track: Option<Box<dyn VideoTrack>>,
        encoder: Option<&'static dyn VideoEncoder>,
        path: PathBuf,
        format: FrameFormat,
        fps: f64,
        size: (u32, u32),
    },
    Mcap {
        writer: Box<McapWriter>,
        channel: Channel,
    },
}

pub struct RunWriter {
    dir: PathBuf,
    run_toml: String,
    sink: Sink,
    written: usize,
}

impl RunWriter {
    /// Starts a run in `dir` (created); `run_toml` is written by [`RunWriter::finish`]. A video
    /// format needs its encoder too ([`RunWriter::with_video`]).
    pub fn create(dir: &Path, format: FrameFormat, fps: f64, run_toml: &str) -> Result<RunWriter, IngestError> {
        std::fs::create_dir_all(dir).map_err(|e| IngestError::io(dir, e))?;
        // A run written again replaces the old one whole: run.toml first (so the folder stops
        // being a run), then every frame source a writer may have left.
        for stale in ["run.toml", "video.avi", "frames.mcap"] {
            let p = dir.join(stale);
            if p.exists() {
                std::fs::remove_file(&p).map_err(|e| IngestError::io(&p, e))?;
            }
        }
        let frames = dir.join("frames");
        if frames.is_dir() {
            std::fs::remove_dir_all(&frames).map_err(|e| IngestError::io(&frames, e))?;
        }
        let images = |ext: &'static str, format: image::ImageFormat| -> Result<Sink, IngestError> {
            let frames = dir.join("frames");
            std::fs::create_dir_all(&frames).map_err(|e| IngestError::io(&frames, e))?;
            Ok(Sink::Images { dir: frames, ext, format })
        };
        let sink = match format {
            FrameFormat::Png => images("png", image::ImageFormat::Png)?,
            FrameFormat::Tiff => images("tif", image::ImageFormat::Tiff)?,
            FrameFormat::Bmp => images("bmp", image::ImageFormat::Bmp)?,
            FrameFormat::Jpeg => images("jpg", image::ImageFormat::Jpeg)?,
            FrameFormat::AviRaw | FrameFormat::AviFfv1 | FrameFormat::AviMjpg => {
                Sink::Video { track: None, encoder: None, path: dir.join("video.avi"), format, fps, size: (0, 0) }
            }
            FrameFormat::McapRaw | FrameFormat::McapPng => {
                let mut writer = McapWriter::create(&dir.join("frames.mcap"))?;
                let enc = if format == FrameFormat::McapRaw { ImageEncoding::Raw } else { ImageEncoding::Png };
                let channel = writer.add_image_channel("/camera/image", enc)?;
                Sink::Mcap { writer: Box::new(writer), channel }
            }
        };
        Ok(RunWriter { dir: dir.to_owned(), run_toml: run_toml.to_owned(), sink, written: 0 })
    }

    /// The encoder a video format's frames go through (ignored by the other formats).
    pub fn with_video(mut self, video: Option<&'static dyn VideoEncoder>) -> RunWriter {
        if let Sink::Video { encoder, .. } = &mut self.sink {
            *encoder = video;
        }
        self
    }

    /// Appends one frame.
    pub fn write(&mut self, frame: &Frame) -> Result<(), IngestError> {
        match &mut self.sink {
            Sink::Images { dir, ext, format } => {
                let path = dir.join(format!("frame_{:06}.{ext}", self.written));
                let bytes = if *format == image::ImageFormat::Png {
                    encode_png(frame).map_err(|m| IngestError::Write { path: path.clone(), message: m.to_string() })?
                } else {
                    encode_image(frame, *format).map_err(|m| IngestError::Write { path: path.clone(), message: m })?
                };
                sandswim_core::atomic_file::write_bytes_atomic(&path, &bytes)?;
            }
            Sink::Video { track, encoder, path, format, fps, size } => {
                if !matches!(frame.pixels, Pixels::Gray8(_)) {
                    return Err(IngestError::Write { path: path.clone(), message: "AVI runs hold 8-bit frames only".into() });
                }
                if track.is_none() {
                    let encoder = encoder.ok_or_else(|| IngestError::Write {
                        path: path.clone(),
                        message: format!("{} needs a video encoder, and none was given to the run writer", format.name()),
                    })?;
                    *track = Some(encoder.open(path, *format, *fps, frame.width, frame.height)?);
                    *size = (frame.width, frame.height);
                }
                if *size != (frame.width, frame.height) {
                    return Err(IngestError::Write {
                        path: path.clone(),
                        message: format!("frame is {}x{}, video is {}x{}", frame.width, frame.height, size.0, size.1),
                    });
                }
                track.as_mut().expect("opened above").write(frame)?;
            }
            Sink::Mcap { writer, channel } => writer.write_frame(*channel, frame)?,
        }
        self.written += 1;
        Ok(())
    }

    /// Closes the frame store and writes `run.toml`: only now is the folder a run.
    pub fn finish(self) -> Result<PathBuf, IngestError> {
        match self.sink {
            Sink::Images { .. } => {}
            Sink::Video { track, .. } => {
                if let Some(t) = track {
                    t.finish()?;
                }
            }
            Sink::Mcap { writer, .. } => (*writer).finish()?,
        }
        sandswim_core::atomic_file::write_bytes_atomic(&self.dir.join("run.toml"), self.run_toml.as_bytes())?;
        Ok(self.dir)
    }
}

/// TIFF, BMP or JPEG bytes of a frame. BMP and JPEG hold 8 bits: 16-bit frames are scaled down.
fn encode_image(frame: &Frame, format: image::ImageFormat) -> Result<Vec<u8>, String> {
    let mut out = std::io::Cursor::new(Vec::new());
    let img = match &frame.pixels {
        Pixels::Gray8(p) => {
            image::DynamicImage::ImageLuma8(image::GrayImage::from_raw(frame.width, frame.height, p.clone()).ok_or("bad frame size")?)
        }
        Pixels::Gray16(p) => {
            let img = image::ImageBuffer::<image::Luma<u16>, _>::from_raw(frame.width, frame.height, p.clone()).ok_or("bad frame size")?;
            let img = image::DynamicImage::ImageLuma16(img);
            if format == image::ImageFormat::Tiff {
                img
            } else {
                image::DynamicImage::ImageLuma8(img.into_luma8())
            }
        }
    };
    if format == image::ImageFormat::Jpeg {
        let enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 95);
        img.write_with_encoder(enc).map_err(|e| e.to_string())?;
    } else {
        img.write_to(&mut out, format).map_err(|e| e.to_string())?;
    }
    Ok(out.into_inner())
}
