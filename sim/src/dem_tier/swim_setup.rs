//! How a DEM swim is set up: the bed's medium and packing, the body's depth, how long it swims,
//! which grains are simulated ([`SwimWindow`]) and how a tapered body's segments are cut
//! ([`Taper`]).

use sandswim_dem::bed::Packing;
use sandswim_dem::media::Medium;

/// How the body is placed in the bed and for how long it swims (lengths in m).
#[derive(Clone, Debug)]
pub struct Setup {
    pub medium: Medium,
    pub packing: Packing,
    /// Depth of the body's mid-plane below the surface.
    pub depth: f64,
    /// Clearance between the body's reach and the walls, and below it to the floor.
    pub margin: f64,
    /// Travel allowed for, as a fraction of the wave speed × the duration (η ≤ this).
    pub travel_allowance: f64,
    pub cycles: f64,
    /// Time step (s); when None the longest within a tenth of the medium's contact time that
    /// divides the record interval ([`Medium::step_dividing`]).
    pub dt: Option<f64>,
    pub seed: u64,
    /// Records of the body every this many seconds (and the window moved with it as often).
    pub record_every_s: f64,
    /// Which grains are simulated (the rest held fixed): the domain moves with the body.
    pub window: SwimWindow,
    /// Whether the joints that open wide enough to take a grain wear a cap ([`super::joint_cap`]).
    pub joint_caps: bool,
    /// The angle (rad) from the body's mean axis at t = 0 to the direction it will travel
    /// ([`super::swimmer::predicted_travel_turn`]): the body starts turned back by it, so that it travels along
    /// the bed rather than drifting towards a side wall.
    pub travel_turn: f64,
    pub taper: Taper,
    /// The particle–particle friction the bed is prepared with, when not the medium's: the
    /// bed's packing is then that friction's, and the swim runs with the medium's.
    pub bed_mu_pp: Option<f64>,
    /// What of the body's rigid motion beyond the plane the grains move (`[dem] free`).
    pub free: Freedom,
    /// The robot's head (`[dem] head`): its block, or a wedge in its place.
    pub head: super::head_shape::HeadShape,
}

/// The body's rigid motions out of the horizontal plane that the grains' forces and gravity
/// drive (`[dem] free` of a scene, a list from `x`, `y`, `yaw`, `z`, `pitch`: the plane's three
/// are always free). Held (the default), the body keeps its depth and lies level, as the thesis'
/// simulated swimmers did; free, it heaves and pitches by Newton–Euler with its mass and its
/// segments' inertia about the pitch axis (the horizontal axis across its mean direction).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Freedom {
    /// Free to move up and down (world z).
    pub heave: bool,
    /// Free to turn nose up or down.
    pub pitch: bool,
}

impl Freedom {
    /// The freedom a scene's list names, or what in it is not a motion this tier frees.
    pub fn parse(names: &[String]) -> Result<Freedom, String> {
        let mut f = Freedom::default();
        for n in names {
            match n.as_str() {
                "x" | "y" | "yaw" => {}
                "z" | "heave" => f.heave = true,
                "pitch" => f.pitch = true,
                "roll" => return Err("`roll` is not free in the DEM tier yet (free: x, y, yaw, z, pitch)".into()),
                other => return Err(format!("`{other}` is not a motion (free: x, y, yaw, z, pitch)")),
            }
        }
        Ok(f)
    }

    /// Whether anything beyond the plane is free.
    pub fn any(&self) -> bool {
        self.heave || self.pitch
    }
}

/// How a tapered body's segments take its taper (`[dem] taper` of a scene).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Taper {
    /// Each segment a block whose width runs from the body's width at its back joint to that at
    /// its front one ([`sandswim_dem::solid::Solid::tapered_block`]): the sides run on from segment to segment, as
    /// the thesis' model tapers "uniformly" (the default).
    Smooth,
    /// Each segment a box of the body's width at its centre: the width steps at every joint,
    /// each step a ledge facing forward along the snout's taper (what the tier did before).
    Stepped,
}

impl Taper {
    /// The taper named `name` (`smooth` or `stepped`).
    pub fn parse(name: &str) -> Option<Taper> {
        match name {
            "smooth" => Some(Taper::Smooth),
            "stepped" => Some(Taper::Stepped),
            _ => None,
        }
    }
}

/// Which of a swim's grains are simulated, the others held fixed where they are (`[dem] window`
/// of a scene: `"around"`, the default, or `true`; `"along"`; `false`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SwimWindow {
    /// Every grain of the bed.
    Whole,
    /// The grains within the margin of the body's reach along the bed (x), across the bed's
    /// whole width and depth.
    Along,
    /// The grains within the margin of a segment's surface: the swath the body can disturb now
    /// (a travelling wave fills a fraction of its bounding box).
    Around,
}

impl SwimWindow {
    /// The window of a scene's `[dem] window` value.
    pub fn parse(value: &toml::Value) -> Option<SwimWindow> {
        match value {
            toml::Value::Boolean(false) => Some(SwimWindow::Whole),
            toml::Value::Boolean(true) => Some(SwimWindow::Around),
            toml::Value::String(s) if s == "around" => Some(SwimWindow::Around),
            toml::Value::String(s) if s == "along" => Some(SwimWindow::Along),
            _ => None,
        }
    }
}

impl Setup {
    pub fn new(medium: Medium, packing: Packing, depth: f64, cycles: f64) -> Setup {
        let margin = (8.0 * medium.diameter_m).max(0.02);
        Setup {
            medium,
            packing,
            depth,
            margin,
            travel_allowance: 0.75,
            cycles,
            dt: None,
            seed: 2010,
            record_every_s: 1e-3,
            window: SwimWindow::Around,
            joint_caps: true,
            travel_turn: 0.0,
            taper: Taper::Smooth,
            bed_mu_pp: None,
            free: Freedom::default(),
            head: super::head_shape::HeadShape::Block,
        }
    }
}
