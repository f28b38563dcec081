//! The CLI's enumerated options, as clap value enums: `--help` lists their values and clap
//! refuses any other with the list.

use clap::ValueEnum;

/// `--method`: how the mid-line is found (`bench tracking` measures each: docs/tracking.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// The model unless its length is far less steady than the skeleton's on the run's
    /// sampled frames.
    Auto,
    /// A centre line fitted to the grey levels across the body: the accurate one in noise
    /// (about 1 ms per 512² frame).
    Model,
    /// The outline's two sides paired and averaged: the fastest (about 0.35 ms per frame).
    Contour,
    /// Thinning and the longest path (about 0.6 ms per frame).
    Skeleton,
}

impl MethodArg {
    pub fn method(self) -> sandswim_tracking::Method {
        use sandswim_tracking::Method;
        match self {
            MethodArg::Auto => Method::Auto,
            MethodArg::Model => Method::Model,
            MethodArg::Contour => Method::Contour,
            MethodArg::Skeleton => Method::Skeleton,
        }
    }
}

/// `predict --tier`: the tier-agreement table's choice per run, or one tier for all.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PredictTierArg {
    /// The tier `tier = "auto"` would choose for each run's body, medium and kinematics.
    Auto,
    /// Resistive force theory: milliseconds a run.
    Rft,
    /// The body in a DEM bed: about an hour a run.
    Dem,
}

/// `reproduce --tier`: the physical tier whose scenes are run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TierArg {
    /// Resistive force theory: seconds per scene.
    Rft,
    /// The body in a DEM bed: hours per scene.
    Dem,
}

impl TierArg {
    pub fn name(self) -> &'static str {
        match self {
            TierArg::Rft => "rft",
            TierArg::Dem => "dem",
        }
    }
}

/// `fit --format`: the points file's format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PointsFormat {
    /// DeepLabCut CSV (three header rows, four with `individuals`).
    Dlc,
    /// SLEAP analysis HDF5.
    Sleap,
    /// XMALab 2D points CSV.
    Xmalab,
    /// A sandswim midlines.csv.
    Midlines,
}

impl PointsFormat {
    pub fn name(self) -> &'static str {
        match self {
            PointsFormat::Dlc => "dlc",
            PointsFormat::Sleap => "sleap",
            PointsFormat::Xmalab => "xmalab",
            PointsFormat::Midlines => "midlines",
        }
    }
}

/// `sim calibrate-rft --medium`: the media the calibration has an element and bed for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CalibratedMedium {
    /// 3 mm glass beads, the sandfish's element.
    #[value(name = "glass-3mm")]
    Glass3mm,
    /// 6 mm plastic spheres, the robot's element.
    #[value(name = "plastic-6mm")]
    Plastic6mm,
}

impl CalibratedMedium {
    pub fn name(self) -> &'static str {
        match self {
            CalibratedMedium::Glass3mm => "glass-3mm",
            CalibratedMedium::Plastic6mm => "plastic-6mm",
        }
    }
}

/// `--friction`: the grains' tangential law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FrictionArg {
    /// A spring per contact cut to μF_n (the default).
    Spring,
    /// Eq. 2's μF_n against the slip, capped at what stops it in a step.
    Coulomb,
}

impl FrictionArg {
    pub fn law(self) -> sandswim_dem::contact::Tangential {
        match self {
            FrictionArg::Spring => sandswim_dem::contact::Tangential::Spring,
            FrictionArg::Coulomb => sandswim_dem::contact::Tangential::Coulomb,
        }
    }
}
