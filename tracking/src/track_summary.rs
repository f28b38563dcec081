//! What tracking found in a run, for `summary.csv` and `tracking.json`.

use crate::head_identity::SegmentVotes;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// What tracking found, for `summary.csv` and `tracking.json`.
#[derive(Clone, Debug, Serialize, Default)]
pub struct TrackSummary {
    pub method: String,
    /// How the method was chosen (`--method auto`), or that it was given.
    pub method_why: String,
    pub mode: String,
    pub frames: usize,
    /// Frames found unreadable while tracking read them (an image sequence, whose first pass
    /// reads only the background's samples); `ingest.json` lists them.
    #[serde(skip)]
    pub faults: Vec<sandswim_ingest::FrameFault>,
    /// Frames whose mid-line (or every marker) is usable for fits.
    pub frames_tracked: usize,
    /// Of those, the frames whose body runs out of view (`cut`).
    pub frames_cut: usize,
    pub flag_counts: BTreeMap<String, usize>,
    pub polarity: String,
    /// The polarity survey's scores, where polarity was detected.
    pub polarity_evidence: Option<crate::polarity::PolarityEvidence>,
    /// The background used, and why.
    pub background: crate::background_choice::BackgroundPlan,
    /// Whether the lamp flickers (each frame's field level then taken out), and why.
    pub flicker: crate::flicker::FlickerCheck,
    pub threshold: f32,
    /// The mask's lower level (hysteresis), where the bodies have faint parts; else the threshold.
    pub low_threshold: f32,
    pub noise_sigma: f32,
    pub contrast: f32,
    pub median_length_px: f64,
    /// Every segment's head decided with agreeing cues.
    pub head_certain: bool,
    /// Head and tail: each segment's cues, votes and verdict.
    pub head: Vec<SegmentVotes>,
    /// Why tracking could not follow the body, where it could not: the stage, the cause, what to try.
    pub problem: Option<String>,
    /// The problem makes the tracks unfit to measure from (a marker that is not one): the run
    /// is rejected, not fitted.
    pub unusable: bool,
    pub outputs: Vec<PathBuf>,
    /// Seconds building the background, polarity and threshold from the samples.
    pub setup_s: f64,
    /// Seconds streaming the frames (decode, segmentation, mid-lines, outputs).
    pub track_s: f64,
    /// Seconds spent decoding the frames: on the thread that reads a video or an MCAP (with
    /// several threads, while the others track the batch before); an image sequence's summed
    /// over the threads, each decoding the frames it tracks.
    pub decode_s: f64,
    /// Of those, seconds closing the outputs: head and tail decided, overlay frames drawn and
    /// encoded, the CSV rewritten head first.
    pub close_s: f64,
}
