//! Writes a run's tracked frames out in order, each line turned to continue the last good
//! one, and gathers what decides head and tail.

use crate::error::TrackError;
use crate::head_identity::FrameCue;
use crate::midline::Midline;
use crate::midline_sink::Sink;
use crate::tracked::Tracked;
use sandswim_core::Flags;

/// Writes tracked frames out in order, each line turned to continue the last good one (chunks
/// start afresh), and gathers what decides head and tail: each usable line's cues, and the
/// segments continuity links (a new one where a line could continue the last either way round).
pub(crate) struct Emitter<'s> {
    pub(crate) last_line: Option<Midline>,
    /// Frames since the last usable line.
    pub(crate) gap: usize,
    pub(crate) all_lengths: Vec<f64>,
    pub(crate) cues: Vec<FrameCue>,
    /// The segment of every frame with a line, in order.
    pub(crate) line_segments: Vec<u32>,
    /// Between segment s and s + 1: 1 weakly linked, 0 not (see [`continue_line`]).
    pub(crate) links: Vec<i8>,
    pub(crate) segment: usize,
    pub(crate) sink: &'s mut Sink,
}

impl<'s> Emitter<'s> {
    /// An emitter writing into `sink`, nothing emitted yet.
    pub(crate) fn new(sink: &'s mut Sink) -> Emitter<'s> {
        Emitter {
            last_line: None,
            gap: 0,
            all_lengths: Vec::new(),
            cues: Vec::new(),
            line_segments: Vec::new(),
            links: Vec::new(),
            segment: 0,
            sink,
        }
    }

    /// Emits a batch's chunks.
    pub(crate) fn take(&mut self, chunks: Vec<Vec<Tracked>>) -> Result<(), TrackError> {
        for chunk in chunks {
            for mut t in chunk {
                let mut segment = None;
                if let Some(line) = t.line.take() {
                    let line = match &self.last_line {
                        Some(last) => {
                            let (line, link, reversed) = continue_line(line, last, self.gap);
                            if reversed {
                                // The taper was scored on the line as the follower turned it.
                                t.station_quality.reverse();
                                t.taper = t.taper.map(|v| -v);
                            }
                            if link != Link::Sure {
                                self.segment += 1;
                                self.links.push((link == Link::Weak) as i8);
                            }
                            line
                        }
                        None => line,
                    };
                    segment = Some(self.segment as u32);
                    self.line_segments.push(self.segment as u32);
                    self.all_lengths.push(line.length());
                    if t.flags.usable() {
                        let c = t.centroid.map(|c| [c.0, c.1]).unwrap_or_else(|| centre(&line.points));
                        self.cues.push(FrameCue::of(&line.points, c, t.taper, self.segment));
                        self.last_line = Some(line.clone());
                        self.gap = 0;
                    }
                    t.line = Some(line);
                }
                if (segment.is_none() || !t.flags.usable()) && !t.flags.contains(Flags::DUPLICATE) {
                    self.gap += 1;
                }
                self.sink.row(t, segment)?;
            }
        }
        Ok(())
    }
}

/// How surely a line continues the last good one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Link {
    /// One way round matches far better.
    Sure,
    /// Better one way, not by much: a new segment, weakly linked.
    Weak,
    /// Either way round (or after a long gap): a new segment, unlinked.
    None,
}

/// `line` turned to continue `last` (station by station the nearer way round), and how surely:
/// sure where the other way is over four times as far (in summed squared distance), weak to
/// 1.7 times; unlinked otherwise or after more than 50 frames without a usable line.
fn continue_line(line: Midline, last: &Midline, gap: usize) -> (Midline, Link, bool) {
    let d = |l: &Midline| l.points.iter().zip(&last.points).map(|(a, b)| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sum::<f64>();
    let r = line.reversed();
    let (dl, dr) = (d(&line), d(&r));
    let reversed = dr < dl;
    let (best, near, far) = if reversed { (r, dr, dl) } else { (line, dl, dr) };
    let link = if gap > 50 {
        Link::None
    } else if near * 4.0 < far {
        Link::Sure
    } else if near * 1.7 < far {
        Link::Weak
    } else {
        Link::None
    };
    (best, link, reversed)
}

fn centre(p: &[[f64; 2]]) -> [f64; 2] {
    let n = p.len().max(1) as f64;
    [p.iter().map(|q| q[0]).sum::<f64>() / n, p.iter().map(|q| q[1]).sum::<f64>() / n]
}
