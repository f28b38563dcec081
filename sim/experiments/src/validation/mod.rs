//! The DEM validation suite (`sandswim sim validate`): the thesis' tests of its granular medium,
//! each a function that runs its simulations and says, against criteria fixed here, whether the
//! engine passes.
//!
//! 1. [`collision`]: binary collisions against a high-accuracy integration of the contact ODE.
//! 2. [`packing`]: packing fractions of the prepared loose and close beds.
//! 3. [`rod_drag`]: the thesis' drag rod (Fig. 35–36): force against orientation and speed.
//! 4. [`wedge_drag`]: lift and drag of the group I wedges against wedge angle (Fig. 67).
//! 5. [`sphere_impact`]: an aluminium ball dropped into 6 mm plastic (Fig. 54).
//! 6. [`time_step`]: the rod's drag at dt and dt/2.
//!
//! `quick` runs small versions of each (small beds, fewer points, shorter drags). Beds are
//! prepared once per run of the suite and kept as checkpoints in the output folder; each drag or
//! impact is a [`trial`] that writes its records (CSV and MCAP) and reuses them when run again.

pub mod collision;
pub mod packing;
pub mod rod_drag;
pub mod sphere_impact;
pub mod time_step;
pub mod trial;
pub mod wedge_drag;

use std::path::PathBuf;

/// How the suite runs.
#[derive(Clone, Debug)]
pub struct Options {
    pub quick: bool,
    /// Output folder: beds, trials, tables.
    pub dir: PathBuf,
    /// Stop a trial once it has run this many steps, as a kill would (its last checkpoint
    /// stays); for testing resumption. None in use.
    pub stop_after: Option<usize>,
    /// The beds' seed ([`SEED`] by default): another seed, another sample of every bed and of
    /// the chaotic flow in every drag (in a folder of its own: beds and trials are kept by name).
    pub seed: u64,
}

pub use sandswim_core::progress::{par_each, Progress};

impl Options {
    /// Where the suite keeps its prepared beds.
    pub fn beds(&self) -> PathBuf {
        self.dir.join("beds")
    }
}

/// The suite's bed seed unless `--seed` says otherwise.
pub const SEED: u64 = 2010;

/// A line of a figure: label and points.
#[derive(Clone, Debug, Default)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

#[derive(Clone, Debug, Default)]
pub struct Figure {
    /// File stem (`rod-drag-angle` → `rod-drag-angle.svg`).
    pub name: String,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

/// A table: column names and rows of cells.
#[derive(Clone, Debug, Default)]
pub struct Table {
    pub name: String,
    pub columns: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

/// Numbers as table cells (4 significant figures).
pub fn cells(v: &[f64]) -> Vec<String> {
    v.iter().map(|x| format!("{:.4}", x)).collect()
}

/// One test's outcome.
#[derive(Clone, Debug, Default)]
pub struct Outcome {
    pub number: usize,
    pub name: String,
    /// Each criterion, as a sentence, and whether it held.
    pub criteria: Vec<(String, bool)>,
    pub tables: Vec<Table>,
    pub figures: Vec<Figure>,
    /// Largest bed simulated, steps simulated in all and the wall time (s).
    pub particles: usize,
    pub steps: usize,
    pub wall_s: f64,
}

impl Outcome {
    pub fn passed(&self) -> bool {
        !self.criteria.is_empty() && self.criteria.iter().all(|c| c.1)
    }
    pub fn check(&mut self, ok: bool, what: String) {
        self.criteria.push((what, ok));
    }
}

/// Mean of a slice.
pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}
