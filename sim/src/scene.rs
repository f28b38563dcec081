//! Scene files (`scenes/*.toml`): body, gait, tier, medium, duration, views, noise, seed, and
//! sweeps that expand one scene into several runs.
//!
//! ```toml
//! name = "sandfish-kinematic"
//! body = "sandfish"            # sandfish | sandfish-flat-head | robot
//! tier = "kinematic"
//! cycles = 2.5                  # or duration_s
//! fps = 250
//! seed = 1
//! [gait]
//! kind = "traveling-wave"      # traveling-wave (eq. 3) | serpenoid (eq. 5) | standing-wave (eq. 6)
//! amplitude_to_wavelength = 0.22
//! periods_on_body = 1.0
//! frequency_hz = 3.0
//! wave_efficiency = 0.54        # kinematic tier: the prescribed η
//! [medium]
//! name = "glass-3mm"
//! grain_mm = 3.0
//! packing_fraction = 0.60
//! [[view]]
//! kind = "xray-dorsal"
//! width = 512
//! height = 512
//! mm_per_px = 0.45
//! [sweep]
//! "gait.frequency_hz" = [2.0, 3.0, 4.0]
//! ```

use crate::body::{robot, sandfish, sandfish_flat_head, Body, BodyKind, Limb, Marker};
use crate::error::SimError;
use crate::gait::Gait;
use crate::render::{OverheadSettings, VisibleSettings, XraySettings};
use sandswim_frames::{FrameFormat, IngestError, TableKeys, View};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub use crate::tier_choice::Tier;

/// The DEM tier's options (`[dem]`): clearance to the walls and floor, the travel the bed is
/// long enough for (a fraction of wave speed × duration), the time step (default: the
/// medium's), the bed's seed, particle–body friction in place of the medium's, and whether only
/// the grains near the body are simulated (`window`: those within the margin of a segment by
/// default, see [`crate::dem_tier::swimmer::SwimWindow`]; the domain moves with the body), and whether the body starts turned
/// so that it travels along the bed (`align`, default true: by the direction the medium's RFT
/// law predicts, when `media/rft-<medium>.toml` or the medium's `rft_law` is there).
#[derive(Clone, PartialEq)]
pub struct DemOptions {
    pub margin_mm: Option<f64>,
    pub travel_allowance: f64,
    pub dt_s: Option<f64>,
    pub seed: u64,
    pub mu_pb: Option<f64>,
    pub mu_pp: Option<f64>,
    /// The particle–particle friction the bed is prepared with, when not the swim's `mu_pp`
    /// (`bed_mu_pp`): beds of one packing fraction, swum with different frictions.
    pub bed_mu_pp: Option<f64>,
    /// The grains' tangential law (`friction = "spring"` (default) or `"coulomb"`).
    pub friction: sandswim_dem::contact::Tangential,
    pub window: crate::dem_tier::swimmer::SwimWindow,
    /// Whether the joints that open wide enough to take a grain wear caps (`joint_caps`, default
    /// true: [`crate::dem_tier::joint_cap`]).
    pub joint_caps: bool,
    pub align: bool,
    /// How a tapered body's segments take the taper (`taper = "smooth"`, the default, or
    /// `"stepped"`: [`crate::dem_tier::swimmer::Taper`]).
    pub taper: crate::dem_tier::swimmer::Taper,
    /// What moves beyond the plane (`free = ["x", "y", "yaw", "z", "pitch"]`; the default holds
    /// depth and pitch: [`crate::dem_tier::swim_setup::Freedom`]).
    pub free: crate::dem_tier::swim_setup::Freedom,
    /// The robot's head (`head = "block" | "wedge" | "two-faced"`, with `head_angle_deg` or
    /// `head_edge`: [`crate::dem_tier::head_shape::HeadShape`]).
    pub head: crate::dem_tier::head_shape::HeadShape,
}

/// As derived, but the default springs left out: a run's `scene_digest` hashes this text, and
/// runs made before the friction could be chosen (all with springs) keep theirs.
impl std::fmt::Debug for DemOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("DemOptions");
        d.field("margin_mm", &self.margin_mm)
            .field("travel_allowance", &self.travel_allowance)
            .field("dt_s", &self.dt_s)
            .field("seed", &self.seed)
            .field("mu_pb", &self.mu_pb)
            .field("mu_pp", &self.mu_pp);
        if self.bed_mu_pp.is_some() {
            d.field("bed_mu_pp", &self.bed_mu_pp);
        }
        if self.friction != sandswim_dem::contact::Tangential::Spring {
            d.field("friction", &self.friction);
        }
        // The taper is always in: runs before it (stepped) are not the default's.
        d.field("window", &self.window).field("joint_caps", &self.joint_caps).field("align", &self.align).field("taper", &self.taper);
        // Held in depth and level, the default, leaves the digest of the runs before it.
        if self.free.any() {
            d.field("free", &self.free);
        }
        if self.head != crate::dem_tier::head_shape::HeadShape::Block {
            d.field("head", &self.head);
        }
        d.finish()
    }
}

impl Tier {
    pub fn name(self) -> &'static str {
        match self {
            Tier::Kinematic => "kinematic",
            Tier::Rft => "rft",
            Tier::Dem => "dem",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Medium {
    pub name: String,
    pub grain_mm: f64,
    pub packing_fraction: f64,
    /// `loose` or `close` (or any label), carried into outputs.
    pub packing: String,
    /// The RFT tier's force law (`rft_law`, a path from the scene's folder; by default
    /// `../media/rft-NAME.toml`, as `sandswim sim calibrate-rft` writes it).
    pub rft_law: Option<crate::rft::force_law::ForceLaw>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ViewSpec {
    pub view: View,
    pub width: u32,
    pub height: u32,
    pub mm_per_px: f64,
    pub format: FrameFormat,
    pub xray: XraySettings,
    pub overhead: OverheadSettings,
    pub visible: VisibleSettings,
    /// The camera's centre offset (mm, image axes) from the middle of the path: a body that
    /// enters the field, or fills it and touches its border.
    pub offset_mm: [f64; 2],
}

#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub path: PathBuf,
    pub name: String,
    /// The sweep values that made this scene from its file (empty without a sweep).
    pub label: String,
    pub body: Body,
    pub tier: Tier,
    pub gait: Gait,
    pub wave_efficiency: f64,
    pub medium: Medium,
    pub fps: f64,
    pub duration_s: f64,
    pub heading_deg: f64,
    /// Depth of the body's mid-plane below the surface (negative: above it).
    pub depth_mm: f64,
    /// Dive angle of the path (0: level at `depth_mm`).
    pub entry_angle_deg: f64,
    pub stations: usize,
    /// Free-body yaw and recoil, or none (the kinematic tier).
    pub recoil: crate::kinematic::Recoil,
    pub seed: u64,
    pub views: Vec<ViewSpec>,
    pub metadata: BTreeMap<String, String>,
    pub dem: DemOptions,
    /// The RFT tier's options (`[rft]`: `head = "tapered" | "flat"`, `limbs = "along" |
    /// "out"`).
    pub rft: crate::rft::swimmer::RftOptions,
    /// With `tier = "auto"`: why the tier it runs was chosen ([`crate::tier_choice`]).
    pub tier_reason: Option<String>,
}

const TOP_KEYS: &[&str] = &[
    "name",
    "body",
    "segments",
    "length_mm",
    "tier",
    "cycles",
    "duration_s",
    "fps",
    "seed",
    "heading_deg",
    "depth_mm",
    "entry_angle_deg",
    "stations",
    "gait",
    "medium",
    "view",
    "sweep",
    "limbs",
    "markers",
    "metadata",
    "recoil",
    "dem",
    "rft",
];

impl Scene {
    /// Reads a scene file and expands its sweep into one scene per combination.
    pub fn load(path: &Path) -> Result<Vec<Scene>, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::Io(sandswim_core::FileError::new(path.to_owned(), e)))?;
        Scene::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<Vec<Scene>, SimError> {
        let table: toml::Table =
            text.parse().map_err(|e: toml::de::Error| SimError::Scene { path: path.to_owned(), message: e.message().to_string() })?;
        let keys = TableKeys::new(path, &table);
        keys.only(TOP_KEYS)?;
        let combos = sweep_combinations(&keys)?;
        combos
            .into_iter()
            .map(|(label, settings)| {
                let mut t = table.clone();
                t.remove("sweep");
                for (key, value) in &settings {
                    set_dotted(&mut t, key, value.clone()).map_err(|m| keys.err(&format!("sweep.{key}"), &m))?;
                }
                let mut scene = Scene::from_table(&t, path)?;
                scene.label = label;
                for (key, value) in settings {
                    scene.metadata.insert(format!("sweep.{key}"), value.to_string());
                }
                Ok(scene)
            })
            .collect()
    }

    /// One scene from its table (a sweep's point already set in it), read in the order its
    /// parts depend on each other: the body, the tier, the gait, the medium, the clock and the
    /// views, the DEM options, the medium's RFT law, the RFT options and the metadata.
    fn from_table(t: &toml::Table, path: &Path) -> Result<Scene, SimError> {
        let k = TableKeys::new(path, t);
        let empty = toml::Table::new();
        let name = k
            .string("name")?
            .unwrap_or_else(|| path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into()));
        let (body_kind, segments, body) = body_of(&k)?;
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let medium_name = k.sub("medium", "medium.", &empty)?.string("name")?.unwrap_or_else(|| {
            if body_kind == BodyKind::Robot {
                "plastic-6mm".into()
            } else {
                "glass-3mm".into()
            }
        });
        let g = k.sub("gait", "gait.", &empty)?;
        let (tier, tier_reason, gait, wave_efficiency) = tier_and_gait(&k, &g, dir, body_kind, segments, &body, &medium_name)?;
        let auto = tier_reason.is_some();
        let m = k.sub("medium", "medium.", &empty)?;
        let mut medium = medium_of(&m, body_kind, medium_name)?;
        let (fps, duration_s) = clock_of(&k, gait.frequency_hz())?;
        let views = views(&k, body_kind)?;
        let d = k.sub("dem", "dem.", &empty)?;
        d.only(DEM_KEYS)?;
        if tier != Tier::Dem && !auto && t.contains_key("dem") {
            return Err(k.err("dem", "options for the dem tier in a scene of another tier").into());
        }
        let dem = dem_options_of(&d)?;
        if dem.head != crate::dem_tier::head_shape::HeadShape::Block && body_kind != BodyKind::Robot {
            return Err(d.err("head", "a head shape is the robot's (body = \"robot\")").into());
        }
        // The medium's RFT law (`rft_law` from the scene's folder, or the shipped one): the RFT
        // tier needs it; an aligned DEM swim takes its predicted heading from it if it is there
        // (without a shipped law it starts along its mean axis).
        let law_use = match tier {
            Tier::Rft => Some(true),
            Tier::Dem if dem.align => Some(false),
            _ => None,
        };
        if let Some(required) = law_use {
            medium.rft_law = rft_law_of(&m, dir, &medium.name, required)?;
        }
        if tier == Tier::Dem && sandswim_dem::media::Medium::by_name(&medium.name).is_none() {
            return Err(m.err("name", &format!("the dem tier knows the media glass-3mm and plastic-6mm, not `{}`", medium.name)).into());
        }
        let r = k.sub("rft", "rft.", &empty)?;
        r.only(&["head", "limbs"])?;
        if tier != Tier::Rft && !auto && t.contains_key("rft") {
            return Err(k.err("rft", "options for the rft tier in a scene of another tier").into());
        }
        let rft = rft_options_of(&r, &body)?;
        Ok(Scene {
            path: path.to_owned(),
            name,
            label: String::new(),
            body,
            tier,
            gait,
            wave_efficiency,
            medium,
            fps,
            duration_s,
            heading_deg: k.number("heading_deg")?.unwrap_or(0.0),
            depth_mm: k.number("depth_mm")?.unwrap_or(if body_kind == BodyKind::Robot { 67.0 } else { 25.0 }),
            entry_angle_deg: k.number("entry_angle_deg")?.unwrap_or(0.0),
            stations: k.count("stations")?.unwrap_or(41).max(3) as usize,
            recoil: match k.string("recoil")?.as_deref() {
                None | Some("free") => crate::kinematic::Recoil::Free,
                Some("none") => crate::kinematic::Recoil::None,
                Some(s) => return Err(k.err("recoil", &format!("`{s}` is not one of free, none")).into()),
            },
            seed: match t.get("seed") {
                None => 1,
                Some(toml::Value::Integer(i)) if *i >= 0 => *i as u64,
                Some(v) => return Err(k.err("seed", &format!("expected a whole number ≥ 0, found {v}")).into()),
            },
            views,
            metadata: metadata_of(t),
            dem,
            rft,
            tier_reason,
        })
    }
}

/// The body (`body`, `segments`, `[[limbs]]`, `[[markers]]`): its kind, its number of segments
/// and the body with its limbs and beads.
fn body_of(k: &TableKeys) -> Result<(BodyKind, usize, Body), SimError> {
    let kinds: Vec<&str> = BodyKind::ALL.iter().map(|b| b.name()).collect();
    let body_kind = match k.string("body")? {
        None => return Err(k.err("body", &format!("missing: one of {}", kinds.join(", "))).into()),
        Some(s) => BodyKind::parse(&s).ok_or_else(|| k.err("body", &format!("`{s}` is not one of {}", kinds.join(", "))))?,
    };
    let segments = k.count("segments")?.map_or(body_kind.default_segments(), |n| n as usize);
    if segments < 2 {
        return Err(k.err("segments", "a body needs at least 2 segments").into());
    }
    let mut body = match body_kind {
        BodyKind::Sandfish => sandfish(segments),
        BodyKind::SandfishFlatHead => sandfish_flat_head(segments),
        BodyKind::Robot => robot(segments),
    };
    if let Some(length_mm) = k.positive("length_mm")? {
        body = body.scaled_to(length_mm);
    }
    body.limbs = limbs(k, &body)?;
    body.markers.extend(beads(k, &body)?);
    Ok((body_kind, segments, body))
}

/// The tier (`tier`: kinematic by default) and the gait; with `auto`, why the tier-agreement
/// table next to the scenes' folder (`../media/tier-agreement.csv`) chose the tier for this
/// body, medium and the gait's A/λ (its truth's) and ξ.
fn tier_and_gait(
    k: &TableKeys,
    g: &TableKeys,
    dir: &Path,
    body_kind: BodyKind,
    segments: usize,
    body: &Body,
    medium: &str,
) -> Result<(Tier, Option<String>, Gait, f64), SimError> {
    let fixed = match k.string("tier")?.as_deref() {
        None | Some("kinematic") => Some(Tier::Kinematic),
        Some("rft") => Some(Tier::Rft),
        Some("dem") => Some(Tier::Dem),
        Some("auto") => None,
        Some(s) => return Err(k.err("tier", &format!("`{s}` is not a tier (kinematic, rft, dem, auto)")).into()),
    };
    if let Some(tier) = fixed {
        let (gait, eta) = gait_of(g, body_kind, body, tier)?;
        return Ok((tier, None, gait, eta));
    }
    // `auto` runs a tier that works η out, as the RFT does.
    let (gait, eta) = gait_of(g, body_kind, body, Tier::Rft)?;
    let table = dir.join("..").join("media").join("tier-agreement.csv");
    let rows =
        crate::tier_choice::read_table(&table).map_err(|e| k.err("tier", &format!("`auto` chooses from the tier-agreement table: {e}")))?;
    let (amplitude_mm, wavelength_mm) = crate::truth::wave_geometry(body, &gait);
    let (tier, why) =
        crate::tier_choice::choose(&rows, body_kind.name(), segments, medium, amplitude_mm / wavelength_mm, gait.periods_on_body());
    Ok((tier, Some(why), gait, eta))
}

/// The gait (`[gait]`: eq. 3's traveling wave, or the serpenoid and standing waves of eqs. 5–6,
/// from β₀ or from A/λ) and, for the kinematic tier, the prescribed η (NaN for the others,
/// which work it out).
fn gait_of(g: &TableKeys, body_kind: BodyKind, body: &Body, tier: Tier) -> Result<(Gait, f64), SimError> {
    g.only(&["kind", "amplitude_to_wavelength", "periods_on_body", "frequency_hz", "beta0_deg", "wave_efficiency"])?;
    let frequency_hz = g.positive("frequency_hz")?.ok_or_else(|| g.err("frequency_hz", "missing"))?;
    let periods_on_body = g.positive("periods_on_body")?.unwrap_or(1.0);
    let a_l = g.positive("amplitude_to_wavelength")?;
    if a_l.is_some_and(|a| a > 1.0) {
        return Err(g.err("amplitude_to_wavelength", "must be at most 1").into());
    }
    let beta0 = g.number("beta0_deg")?.map(f64::to_radians);
    let kind = g.string("kind")?.unwrap_or_else(|| if body_kind == BodyKind::Robot { "serpenoid".into() } else { "traveling-wave".into() });
    let gait = match kind.as_str() {
        "traveling-wave" => Gait::TravelingWave {
            amplitude_to_wavelength: a_l.ok_or_else(|| g.err("amplitude_to_wavelength", "missing (eq. 3 needs A/λ)"))?,
            periods_on_body,
            frequency_hz,
        },
        "serpenoid" | "standing-wave" => {
            let beta0_rad = match (beta0, a_l) {
                (Some(b), _) => b,
                (None, Some(a)) => crate::truth::serpenoid_beta0_for(body, a, periods_on_body)?,
                (None, None) => return Err(g.err("beta0_deg", "missing: give beta0_deg or amplitude_to_wavelength").into()),
            };
            if kind == "serpenoid" {
                Gait::Serpenoid { beta0_rad, periods_on_body, frequency_hz }
            } else {
                Gait::StandingWave { beta0_rad, periods_on_body, frequency_hz }
            }
        }
        other => return Err(g.err("kind", &format!("`{other}` is not one of traveling-wave, serpenoid, standing-wave")).into()),
    };
    let wave_efficiency = match (tier, g.number("wave_efficiency")?) {
        (Tier::Kinematic, None) => return Err(g.err("wave_efficiency", "missing: the kinematic tier needs the prescribed η").into()),
        (Tier::Kinematic, Some(eta)) => eta,
        (Tier::Rft | Tier::Dem, None) => f64::NAN,
        (Tier::Rft | Tier::Dem, Some(_)) => {
            return Err(g.err("wave_efficiency", "the rft and dem tiers work η out; give it only for the kinematic tier").into())
        }
    };
    if tier == Tier::Kinematic && !(0.0..=1.0).contains(&wave_efficiency) {
        return Err(g.err("wave_efficiency", "must be between 0 and 1").into());
    }
    Ok((gait, wave_efficiency))
}

/// The medium (`[medium]`), its RFT law not yet read ([`rft_law_of`]).
fn medium_of(m: &TableKeys, body_kind: BodyKind, name: String) -> Result<Medium, SimError> {
    m.only(&["name", "grain_mm", "packing_fraction", "packing", "rft_law"])?;
    let default_grain = if body_kind == BodyKind::Robot { 6.0 } else { 3.0 };
    let medium = Medium {
        name,
        grain_mm: m.positive("grain_mm")?.unwrap_or(default_grain),
        packing_fraction: m.positive("packing_fraction")?.unwrap_or(0.6),
        packing: m.string("packing")?.unwrap_or_else(|| "loose".into()),
        rft_law: None,
    };
    if medium.packing_fraction >= 0.75 {
        return Err(m.err("packing_fraction", "must be below 0.75 (random close packing of spheres is 0.64)").into());
    }
    Ok(medium)
}

/// The frame rate and the duration (`cycles` of the gait at `frequency_hz`, or `duration_s`):
/// between 2 frames and a million.
fn clock_of(k: &TableKeys, frequency_hz: f64) -> Result<(f64, f64), SimError> {
    let fps = k.positive("fps")?.ok_or_else(|| k.err("fps", "missing"))?;
    let duration_s = match (k.positive("cycles")?, k.positive("duration_s")?) {
        (Some(c), None) => c / frequency_hz,
        (None, Some(d)) => d,
        (None, None) => return Err(k.err("cycles", "missing: give cycles or duration_s").into()),
        (Some(_), Some(_)) => return Err(k.err("duration_s", "give cycles or duration_s, not both").into()),
    };
    let frames = (duration_s * fps).round();
    if !(2.0..=1e6).contains(&frames) {
        return Err(k.err("fps", &format!("{frames} frames: between 2 and a million expected")).into());
    }
    Ok((fps, duration_s))
}

/// The keys of `[dem]`.
const DEM_KEYS: &[&str] = &[
    "margin_mm",
    "travel_allowance",
    "dt_s",
    "seed",
    "mu_pb",
    "mu_pp",
    "bed_mu_pp",
    "friction",
    "window",
    "joint_caps",
    "align",
    "taper",
    "free",
    "head",
    "head_angle_deg",
    "head_edge",
];

/// The DEM tier's options (`[dem]`, its keys already checked against [`DEM_KEYS`]).
fn dem_options_of(d: &TableKeys) -> Result<DemOptions, SimError> {
    let friction = match d.string("friction")? {
        None => sandswim_dem::contact::Tangential::default(),
        Some(name) => sandswim_dem::contact::Tangential::parse(&name).map_err(|e| d.err("friction", &e.to_string()))?,
    };
    let window = match d.table.get("window") {
        None => crate::dem_tier::swimmer::SwimWindow::Around,
        Some(v) => crate::dem_tier::swimmer::SwimWindow::parse(v)
            .ok_or_else(|| d.err("window", &format!("expected \"around\", \"along\", true or false, found {v}")))?,
    };
    let taper = match d.string("taper")? {
        None => crate::dem_tier::swimmer::Taper::Smooth,
        Some(name) => crate::dem_tier::swimmer::Taper::parse(&name)
            .ok_or_else(|| d.err("taper", &format!("expected \"smooth\" or \"stepped\", found \"{name}\"")))?,
    };
    let free = match d.table.get("free") {
        None => crate::dem_tier::swim_setup::Freedom::default(),
        Some(toml::Value::Array(items)) => {
            let names: Vec<String> = items
                .iter()
                .map(|v| v.as_str().map(str::to_string).ok_or_else(|| d.err("free", &format!("expected names of motions, found {v}"))))
                .collect::<Result<_, _>>()?;
            crate::dem_tier::swim_setup::Freedom::parse(&names).map_err(|e| d.err("free", &e))?
        }
        Some(v) => {
            return Err(d.err("free", &format!("expected a list such as [\"x\", \"y\", \"yaw\", \"z\", \"pitch\"], found {v}")).into())
        }
    };
    let head = match d.string("head")? {
        None if d.table.contains_key("head_angle_deg") || d.table.contains_key("head_edge") => {
            return Err(d.err("head", "head_angle_deg and head_edge need head = \"wedge\" or \"two-faced\"").into())
        }
        None => crate::dem_tier::head_shape::HeadShape::Block,
        Some(name) => crate::dem_tier::head_shape::HeadShape::parse(&name, d.number("head_angle_deg")?, d.number("head_edge")?)
            .map_err(|e| d.err("head", &e))?,
    };
    Ok(DemOptions {
        margin_mm: d.positive("margin_mm")?,
        travel_allowance: d.positive("travel_allowance")?.unwrap_or(0.75),
        dt_s: d.positive("dt_s")?,
        seed: d.count("seed")?.map(u64::from).unwrap_or(2010),
        mu_pb: d.number("mu_pb")?,
        mu_pp: d.number("mu_pp")?,
        bed_mu_pp: d.positive("bed_mu_pp")?,
        friction,
        window,
        joint_caps: d.boolean("joint_caps")?.unwrap_or(true),
        align: d.boolean("align")?.unwrap_or(true),
        taper,
        free,
        head,
    })
}

/// The medium's RFT force law: `rft_law` (a path from the scene's folder `dir`), else the
/// shipped `../media/rft-NAME.toml`. A missing law is an error when `required` (the RFT tier)
/// or when named, and otherwise None.
fn rft_law_of(m: &TableKeys, dir: &Path, medium: &str, required: bool) -> Result<Option<crate::rft::force_law::ForceLaw>, SimError> {
    let (law_path, given) = match m.string("rft_law")? {
        Some(p) => (dir.join(p), true),
        None => (dir.join("..").join("media").join(format!("rft-{medium}.toml")), false),
    };
    match std::fs::read_to_string(&law_path) {
        Ok(text) => Ok(Some(
            crate::rft::force_law::ForceLaw::from_toml(&text, &law_path.display().to_string())
                .map_err(|e| m.err("rft_law", &e.to_string()))?,
        )),
        Err(e) if required => Err(m
            .err(
                "rft_law",
                &format!(
                    "the rft tier needs the medium's force law: {}: {e} (make it \
                    with `sandswim sim calibrate-rft --medium {medium} --out DIR`)",
                    law_path.display(),
                ),
            )
            .into()),
        Err(e) if given => Err(m.err("rft_law", &format!("{}: {e}", law_path.display())).into()),
        Err(_) => Ok(None),
    }
}

/// The RFT tier's options (`[rft]`: `head = "tapered" | "flat"`, `limbs = "along" | "out"`, the
/// latter only for a body with limbs).
fn rft_options_of(r: &TableKeys, body: &Body) -> Result<crate::rft::swimmer::RftOptions, SimError> {
    Ok(crate::rft::swimmer::RftOptions {
        flat_head: match r.string("head")?.as_deref() {
            None | Some("tapered") => false,
            Some("flat") => true,
            Some(s) => return Err(r.err("head", &format!("`{s}` is not one of tapered, flat")).into()),
        },
        limbs: match r.string("limbs")?.as_deref() {
            None | Some("along") => false,
            Some("out") if body.limbs.is_empty() => return Err(r.err("limbs", "`out`, but the body has no [[limbs]]").into()),
            Some("out") => true,
            Some(s) => return Err(r.err("limbs", &format!("`{s}` is not one of along (laid along the sides), out")).into()),
        },
    })
}

/// The scene's `[metadata]`, each value as text.
fn metadata_of(t: &toml::Table) -> BTreeMap<String, String> {
    let mut metadata = BTreeMap::new();
    if let Some(toml::Value::Table(meta)) = t.get("metadata") {
        for (key, v) in meta {
            metadata.insert(
                key.clone(),
                match v {
                    toml::Value::String(s) => s.clone(),
                    other => other.to_string(),
                },
            );
        }
    }
    metadata
}

impl Scene {
    /// Frame times of the run.
    pub fn times(&self) -> Vec<f64> {
        let n = (self.duration_s * self.fps).round() as usize;
        (0..n).map(|i| i as f64 / self.fps).collect()
    }
}

/// Arc length `s_mm` of a limb or bead: present and on the body.
fn position_on_body(t: &TableKeys, body: &Body) -> Result<f64, IngestError> {
    let s_mm = t.non_negative("s_mm")?.ok_or_else(|| t.err("s_mm", "missing"))?;
    if s_mm > body.length_mm {
        return Err(t.err("s_mm", &format!("{s_mm} mm is beyond the tail ({} mm)", body.length_mm)));
    }
    Ok(s_mm)
}

fn limbs(k: &TableKeys, body: &Body) -> Result<Vec<Limb>, IngestError> {
    k.tables("limbs", "limbs.")?
        .iter()
        .map(|l| {
            l.only(&["s_mm", "length_mm", "width_mm", "angle_deg"])?;
            Ok(Limb {
                s_mm: position_on_body(l, body)?,
                length_mm: l.positive("length_mm")?.ok_or_else(|| l.err("length_mm", "missing"))?,
                width_mm: l.positive("width_mm")?.unwrap_or(2.0),
                angle_deg: l.number("angle_deg")?.unwrap_or(10.0),
            })
        })
        .collect()
}

fn beads(k: &TableKeys, body: &Body) -> Result<Vec<Marker>, IngestError> {
    k.tables("markers", "markers.")?
        .iter()
        .map(|m| {
            m.only(&["name", "s_mm", "radius_mm"])?;
            let s_mm = position_on_body(m, body)?;
            Ok(Marker {
                name: m.string("name")?.unwrap_or_else(|| format!("bead@{s_mm}")),
                s_mm,
                radius_mm: m.positive("radius_mm")?.unwrap_or(1.0),
                height_mm: 0.0,
            })
        })
        .collect()
}

fn views(k: &TableKeys, body: BodyKind) -> Result<Vec<ViewSpec>, IngestError> {
    let tables = k.tables("view", "view.")?;
    if tables.is_empty() {
        return Err(k.err("view", "missing: at least one [[view]]"));
    }
    let mut out = Vec::new();
    for v in &tables {
        v.only(&[
            "kind",
            "width",
            "height",
            "mm_per_px",
            "format",
            "bit_depth",
            "photons_per_px",
            "background_grey",
            "blur_px",
            "vignetting",
            "field_of_view",
            "pincushion_k1",
            "path_mm",
            "grain_texture",
            "surface_row",
            "light_azimuth_deg",
            "light_elevation_deg",
            "relief",
            "mu_body_per_mm",
            "mu_grain_per_mm",
            "offset_x_mm",
            "offset_y_mm",
            "field_grey",
            "body_grey",
            "shading",
            "speckle",
            "speckle_px",
            "noise_grey",
            "debris",
            "dark_corner",
        ])?;
        let view = match v.string("kind")?.as_deref() {
            Some(s) => View::parse(s)
                .ok_or_else(|| v.err("kind", &format!("`{s}` is not one of xray-dorsal, xray-sagittal, overhead, visible")))?,
            None => return Err(v.err("kind", "missing")),
        };
        if view == View::Overhead && body != BodyKind::Robot {
            return Err(v.err("kind", "overhead views show the robot's mast balls: use body = \"robot\""));
        }
        let mut xray = XraySettings::default();
        let mut overhead = OverheadSettings::default();
        let mut visible = VisibleSettings::default();
        if let Some(b) = v.count("bit_depth")? {
            if b != 8 && b != 16 {
                return Err(v.err("bit_depth", "8 or 16"));
            }
            if b == 16 && matches!(view, View::Overhead | View::Visible) {
                return Err(v.err("bit_depth", "overhead and visible video is 8-bit"));
            }
            xray.bit_depth = b as u8;
        }
        let num = |key: &str, into: &mut f64| -> Result<(), IngestError> {
            if let Some(x) = v.number(key)? {
                if x < 0.0 {
                    return Err(v.err(key, "must be ≥ 0"));
                }
                *into = x;
            }
            Ok(())
        };
        num("photons_per_px", &mut xray.photons_per_px)?;
        num("photons_per_px", &mut overhead.photons_per_px)?;
        num("blur_px", &mut xray.blur_px)?;
        num("blur_px", &mut overhead.blur_px)?;
        num("background_grey", &mut xray.background_grey)?;
        num("vignetting", &mut xray.vignetting)?;
        num("field_of_view", &mut xray.field_of_view)?;
        num("path_mm", &mut xray.path_mm)?;
        num("grain_texture", &mut xray.grain_texture)?;
        num("mu_body_per_mm", &mut xray.mu_body_per_mm)?;
        num("mu_grain_per_mm", &mut xray.mu_grain_per_mm)?;
        num("surface_row", &mut xray.surface_row)?;
        num("light_azimuth_deg", &mut overhead.light_azimuth_deg)?;
        num("light_elevation_deg", &mut overhead.light_elevation_deg)?;
        num("relief", &mut overhead.relief)?;
        num("blur_px", &mut visible.blur_px)?;
        num("field_grey", &mut visible.field_grey)?;
        num("body_grey", &mut visible.body_grey)?;
        num("shading", &mut visible.shading)?;
        num("speckle", &mut visible.speckle)?;
        num("speckle_px", &mut visible.speckle_px)?;
        num("noise_grey", &mut visible.noise_grey)?;
        num("dark_corner", &mut visible.dark_corner)?;
        if let Some(n) = v.count("debris")? {
            visible.debris = n;
        }
        if visible.field_grey > 255.0 || visible.body_grey > 255.0 {
            return Err(v.err(if visible.field_grey > 255.0 { "field_grey" } else { "body_grey" }, "must be ≤ 255 (8-bit video)"));
        }
        let offset_mm = [v.number("offset_x_mm")?.unwrap_or(0.0), v.number("offset_y_mm")?.unwrap_or(0.0)];
        if let Some(k1) = v.number("pincushion_k1")? {
            xray.pincushion_k1 = k1;
        }
        let format = match v.string("format")?.as_deref() {
            None => FrameFormat::Png,
            Some(s) => FrameFormat::parse(s)
                .ok_or_else(|| v.err("format", &format!("`{s}` is not one of {}", FrameFormat::ALL.map(|f| f.name()).join(", "))))?,
        };
        out.push(ViewSpec {
            view,
            width: v.count("width")?.unwrap_or(512),
            height: v.count("height")?.unwrap_or(512),
            mm_per_px: v.positive("mm_per_px")?.ok_or_else(|| v.err("mm_per_px", "missing"))?,
            format,
            xray,
            overhead,
            visible,
            offset_mm,
        });
    }
    Ok(out)
}

/// Every combination of the `[sweep]` table's arrays, with a label like `f3-seed2`.
/// One point of a sweep: its label and the keys it sets.
type SweepPoint = (String, Vec<(String, toml::Value)>);

fn sweep_combinations(k: &TableKeys) -> Result<Vec<SweepPoint>, IngestError> {
    let Some(v) = k.table.get("sweep") else { return Ok(vec![(String::new(), Vec::new())]) };
    let t = v.as_table().ok_or_else(|| k.err("sweep", "expected a table of arrays"))?;
    let mut combos: Vec<(String, Vec<(String, toml::Value)>)> = vec![(String::new(), Vec::new())];
    for (key, values) in t {
        let arr = values
            .as_array()
            .filter(|a| !a.is_empty())
            .ok_or_else(|| k.err(&format!("sweep.{key}"), "expected a non-empty array of values"))?;
        let short = key.rsplit('.').next().unwrap_or(key);
        let short = match short {
            "frequency_hz" => "f",
            "amplitude_to_wavelength" => "al",
            "periods_on_body" => "xi",
            "wave_efficiency" => "eta",
            other => other,
        };
        // A label names a run's folder: a path swept (a force law's file, say) is named by its
        // file stem, or by the whole path with its separators turned to `_` when two stems agree.
        let stem = |s: &str| std::path::Path::new(s).file_stem().map(|x| x.to_string_lossy().into_owned()).unwrap_or_default();
        let stems: Vec<String> = arr.iter().filter_map(|v| v.as_str()).map(stem).collect();
        let distinct = stems.iter().all(|a| !a.is_empty() && stems.iter().filter(|b| *b == a).count() == 1);
        let mut next = Vec::new();
        for (label, set) in &combos {
            for value in arr {
                let text = match value {
                    toml::Value::String(s) if !s.contains(['/', '\\']) && (!distinct || !names_a_file(s)) => s.clone(),
                    toml::Value::String(s) if distinct => stem(s),
                    toml::Value::String(s) => s.trim_start_matches(['/', '\\']).replace(['/', '\\'], "_"),
                    other => other.to_string(),
                };
                let label = if label.is_empty() { format!("{short}{text}") } else { format!("{label}-{short}{text}") };
                let mut set = set.clone();
                set.push((key.clone(), value.clone()));
                next.push((label, set));
            }
        }
        combos = next;
    }
    Ok(combos)
}

/// Whether a swept string reads as a file's name (`law.toml`): a stem and an alphabetic extension.
fn names_a_file(s: &str) -> bool {
    let p = std::path::Path::new(s);
    p.file_stem().is_some_and(|x| !x.is_empty())
        && p.extension().is_some_and(|e| !e.is_empty() && e.to_string_lossy().chars().all(|c| c.is_ascii_alphabetic()))
}

fn set_dotted(t: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().ok_or("empty key")?;
    let mut cur = t;
    for p in parts {
        cur = cur
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| format!("`{p}` is not a table"))?;
    }
    cur.insert(last.to_string(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = r#"
name = "t"
body = "sandfish"
cycles = 2
fps = 100
[gait]
amplitude_to_wavelength = 0.2
frequency_hz = 2.0
wave_efficiency = 0.5
[[view]]
kind = "xray-dorsal"
mm_per_px = 0.5
"#;

    /// `auto` weighs the table's rows near the scene's kinematics: the sandfish at A/λ 0.2 where
    /// the RFT agrees, at 0.3 where it does not.
    #[test]
    fn auto_chooses_by_the_scene_s_kinematics() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(dir.path().join("media")).unwrap();
        std::fs::create_dir_all(dir.path().join("scenes")).unwrap();
        let row = |a: f64, rft: f64, dem: f64| crate::tier_choice::AgreementRow {
            body: "sandfish".into(),
            segments: 50,
            medium: "glass-3mm".into(),
            scene: "s".into(),
            label: String::new(),
            amplitude_to_wavelength: a,
            periods_on_body: 1.0,
            eta_rft: rft,
            eta_dem: dem,
            bl_rft: 0.4,
            bl_dem: 0.4,
            wall_rft_s: 0.004,
            wall_dem_s: 800.0,
            particles_dem: 78_000,
        };
        let table = [row(0.2, 0.57, 0.59), row(0.3, 0.67, 0.58)].iter().map(|r| r.cells().join(",")).collect::<Vec<_>>().join("\n");
        std::fs::write(
            dir.path().join("media/tier-agreement.csv"),
            format!("{}\n{table}\n", crate::tier_choice::AgreementRow::COLUMNS.join(",")),
        )
        .unwrap();
        std::fs::write(
            dir.path().join("media/rft-glass-3mm.toml"),
            "medium = \"glass-3mm\"\nwidth_mm = 16.0\ndepth_mm = 29.0\nsource = \"t\"\npsi_deg = [0.0, 90.0]\nperp_n_per_m = [0.0, 20.0]\npar_n_per_m = [3.0, 0.0]\n",
        )
        .unwrap();
        let path = dir.path().join("scenes/a.toml");
        let at = |a: &str| {
            let text = SCENE
                .replace("wave_efficiency = 0.5\n", "")
                .replace("amplitude_to_wavelength = 0.2", &format!("amplitude_to_wavelength = {a}"));
            Scene::parse(&format!("tier = \"auto\"\n{text}"), &path).unwrap().remove(0)
        };
        let (near, folded) = (at("0.2"), at("0.3"));
        assert_eq!(near.tier, Tier::Rft, "{:?}", near.tier_reason);
        assert_eq!(folded.tier, Tier::Dem, "{:?}", folded.tier_reason);
        assert!(folded.tier_reason.unwrap().contains("A/λ 0.300"));
    }

    #[test]
    fn parses_defaults_and_sweeps() {
        let s = Scene::parse(SCENE, Path::new("s.toml")).unwrap();
        assert_eq!(s.len(), 1);
        let s = &s[0];
        assert_eq!(s.body.segments(), 50);
        assert_eq!(s.times().len(), 100);
        assert_eq!(s.views[0].width, 512);
        let swept =
            Scene::parse(&format!("{SCENE}[sweep]\n\"gait.frequency_hz\" = [1.0, 2.0]\nseed = [1, 2, 3]\n"), Path::new("s.toml")).unwrap();
        assert_eq!(swept.len(), 6);
        assert_eq!(swept[5].label, "f2.0-seed3");
        assert_eq!(swept[5].gait.frequency_hz(), 2.0);
        assert_eq!(swept[5].seed, 3);
    }

    /// `[dem] friction`: springs by default — with the options' text (hashed into a run's scene
    /// digest) as before the key existed — Coulomb's law when asked, anything else refused.
    #[test]
    fn dem_friction_is_springs_unless_asked() {
        let dem = |extra: &str| {
            Scene::parse(
                &format!("tier = \"dem\"\n{}[medium]\nname = \"glass-3mm\"\n[dem]\n{extra}", SCENE.replace("wave_efficiency = 0.5\n", "")),
                Path::new("s.toml"),
            )
            .map(|s| s[0].dem.clone())
        };
        let d = dem("").unwrap();
        assert_eq!(d.friction, sandswim_dem::contact::Tangential::Spring);
        assert_eq!(
            format!("{d:?}"),
            "DemOptions { margin_mm: None, travel_allowance: 0.75, dt_s: None, seed: 2010, mu_pb: None, mu_pp: \
            None, window: Around, joint_caps: true, align: true, taper: Smooth }"
        );
        let c = dem("friction = \"coulomb\"\n").unwrap();
        assert_eq!(c.friction, sandswim_dem::contact::Tangential::Coulomb);
        assert!(format!("{c:?}").contains("friction: Coulomb"));
        let e = dem("friction = \"sticky\"\n").unwrap_err().to_string();
        assert!(e.contains("friction") && e.contains("sticky") && e.contains("coulomb"), "{e}");
        // A bed prepared with another friction: in the options' text only when given.
        let b = dem("mu_pp = 0.2\nbed_mu_pp = 0.1\n").unwrap();
        assert_eq!((b.mu_pp, b.bed_mu_pp), (Some(0.2), Some(0.1)));
        assert!(format!("{b:?}").contains("bed_mu_pp: Some(0.1)"));
        assert!(dem("bed_mu_pp = -0.1\n").unwrap_err().to_string().contains("bed_mu_pp"));
    }

    #[test]
    fn swept_paths_label_runs_by_their_file() {
        let sweep = |paths: &str| {
            Scene::parse(&format!("{SCENE}[sweep]\n\"medium.rft_law\" = [{paths}]\n"), Path::new("s.toml"))
                .unwrap()
                .iter()
                .map(|s| s.label.clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(sweep("\"laws/a.toml\", \"/x/b.toml\""), ["rft_lawa", "rft_lawb"]);
        // Two files of one name in different folders: the whole path, no separator left.
        assert_eq!(sweep("\"p/law.toml\", \"/q/law.toml\""), ["rft_lawp_law.toml", "rft_lawq_law.toml"]);
        // Bare file names (beside the scene) by their stems too.
        assert_eq!(sweep("\"a.toml\", \"b.toml\""), ["rft_lawa", "rft_lawb"]);
    }

    #[test]
    fn errors_name_the_key() {
        let bad = SCENE.replace("frequency_hz = 2.0", "frequency_hz = -2.0");
        let e = Scene::parse(&bad, Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains("s.toml") && e.contains("`gait.frequency_hz`"), "{e}");
        let bad = SCENE.replace("body = \"sandfish\"", "body = \"eel\"");
        let e = Scene::parse(&bad, Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains("`body`") && e.contains("robot"), "{e}");
        let bad = SCENE.replace("mm_per_px = 0.5", "mm_per_px = 0.5\nzoom = 2");
        let e = Scene::parse(&bad, Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains("`view.zoom`") && e.contains("unknown"), "{e}");
        let e = Scene::parse(&SCENE.replace("name = \"t\"", "name = \"t\"\ntier = \"dem\""), Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains("`gait.wave_efficiency`") && e.contains("work η out"), "a dem scene gives no η: {e}");
        let dir = tempfile::tempdir().unwrap();
        let law = crate::rft::force_law::ForceLaw {
            medium: "m".into(),
            width_mm: 10.0,
            depth_mm: 20.0,
            source: "test".into(),
            psi_deg: vec![0.0, 90.0],
            perp_n_per_m: vec![0.0, 30.0],
            par_n_per_m: vec![10.0, 0.0],
            head_drag_n: None,
            fit: None,
        };
        std::fs::write(dir.path().join("law.toml"), toml::to_string(&law).unwrap()).unwrap();
        let rft = SCENE.replace("name = \"t\"", "name = \"t\"\ntier = \"rft\"").replace("wave_efficiency = 0.5\n", "")
            + &format!("[medium]\nname = \"m\"\nrft_law = {:?}\n", dir.path().join("law.toml").display().to_string());
        let ok = &Scene::parse(&format!("{rft}\n[rft]\nhead = \"flat\"\n"), Path::new("s.toml")).unwrap()[0];
        assert!(ok.rft.flat_head && !ok.rft.limbs);
        let e = Scene::parse(&format!("{rft}\n[rft]\nhead = \"round\"\n"), Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains("`rft.head`") && e.contains("tapered, flat"), "{e}");
        let e = Scene::parse(&format!("{rft}\n[rft]\nlimbs = \"out\"\n"), Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains("`rft.limbs`") && e.contains("no [[limbs]]"), "{e}");
        let e = Scene::parse(&format!("{SCENE}\n[rft]\nhead = \"flat\"\n"), Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains("`rft`"), "[rft] in a kinematic scene: {e}");
        let e = Scene::parse(&format!("{SCENE}\n[dem]\nmargin_mm = 5\n"), Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains("`dem`"), "[dem] in a kinematic scene: {e}");
    }

    /// `[dem] window`: around the body unless a scene asks for the span along the bed or the
    /// whole bed; another value is refused by name.
    #[test]
    fn dem_window_option() {
        let dem = SCENE.replace("name = \"t\"", "name = \"t\"\ntier = \"dem\"").replace("wave_efficiency = 0.5\n", "")
            + "[medium]\nname = \"glass-3mm\"\n";
        use crate::dem_tier::swimmer::SwimWindow;
        let window = |line: &str| Scene::parse(&format!("{dem}\n[dem]\n{line}\n"), Path::new("s.toml")).map(|s| s[0].dem.window);
        assert_eq!(Scene::parse(&dem, Path::new("s.toml")).unwrap()[0].dem.window, SwimWindow::Around);
        assert_eq!(window("window = true").unwrap(), SwimWindow::Around);
        assert_eq!(window("window = \"along\"").unwrap(), SwimWindow::Along);
        assert_eq!(window("window = false").unwrap(), SwimWindow::Whole);
        for bad in ["window = 3", "window = \"box\""] {
            let e = window(bad).unwrap_err().to_string();
            assert!(e.contains("dem.window") && e.contains("\"along\""), "{e}");
        }
    }

    /// `[dem] taper`: smooth unless a scene asks for the stepped boxes; another value is
    /// refused by name.
    #[test]
    fn dem_taper_option() {
        let dem = SCENE.replace("name = \"t\"", "name = \"t\"\ntier = \"dem\"").replace("wave_efficiency = 0.5\n", "")
            + "[medium]\nname = \"glass-3mm\"\n";
        use crate::dem_tier::swimmer::Taper;
        let taper = |line: &str| Scene::parse(&format!("{dem}\n[dem]\n{line}\n"), Path::new("s.toml")).map(|s| s[0].dem.taper);
        assert_eq!(Scene::parse(&dem, Path::new("s.toml")).unwrap()[0].dem.taper, Taper::Smooth);
        assert_eq!(taper("taper = \"stepped\"").unwrap(), Taper::Stepped);
        let e = taper("taper = \"round\"").unwrap_err().to_string();
        assert!(e.contains("dem.taper") && e.contains("\"stepped\""), "{e}");
    }

    /// `[dem] free`: held in depth and level by default; `z` and `pitch` free them; roll and
    /// unknown names are refused by name; the default leaves the scene's digest as it was.
    #[test]
    fn dem_free_option() {
        let dem = SCENE.replace("name = \"t\"", "name = \"t\"\ntier = \"dem\"").replace("wave_efficiency = 0.5\n", "")
            + "[medium]\nname = \"glass-3mm\"\n";
        use crate::dem_tier::swim_setup::Freedom;
        let free = |line: &str| Scene::parse(&format!("{dem}\n[dem]\n{line}\n"), Path::new("s.toml")).map(|s| s[0].dem.free);
        let held = &Scene::parse(&dem, Path::new("s.toml")).unwrap()[0];
        assert_eq!(held.dem.free, Freedom::default());
        assert_eq!(free("free = [\"x\", \"y\", \"yaw\", \"z\", \"pitch\"]").unwrap(), Freedom { heave: true, pitch: true });
        assert_eq!(free("free = [\"x\", \"y\", \"yaw\", \"z\"]").unwrap(), Freedom { heave: true, pitch: false });
        assert!(!format!("{:?}", held.dem).contains("free"));
        assert!(format!("{:?}", Scene::parse(&format!("{dem}\n[dem]\nfree = [\"pitch\"]\n"), Path::new("s.toml")).unwrap()[0].dem)
            .contains("free"));
        for (line, says) in [("free = [\"roll\"]", "roll"), ("free = [\"spin\"]", "`spin`"), ("free = \"z\"", "a list")] {
            let e = free(line).unwrap_err().to_string();
            assert!(e.contains("dem.free") && e.contains(says), "{line}: {e}");
        }
    }

    /// `[dem] head`: the robot's block unless a scene names a wedge (with its α) or a two-faced
    /// head (with its edge); the sandfish has none; a head is in the digest only when not the
    /// block.
    #[test]
    fn dem_head_option() {
        use crate::dem_tier::head_shape::HeadShape;
        let robot = "name = \"r\"\nbody = \"robot\"\ntier = \"dem\"\ncycles = 1\nfps = 10\n[gait]\nkind = \"serpenoid\"\namplitude_to_wavelength = 0.2\n\
            periods_on_body = 1.0\nfrequency_hz = 0.5\n[[view]]\nkind = \"overhead\"\nwidth = 64\nheight = 64\nmm_per_px = 10\n";
        let head = |lines: &str| Scene::parse(&format!("{robot}[dem]\n{lines}\n"), Path::new("s.toml")).map(|s| s[0].dem.head);
        assert_eq!(Scene::parse(robot, Path::new("s.toml")).unwrap()[0].dem.head, HeadShape::Block);
        assert_eq!(head("head = \"wedge\"\nhead_angle_deg = 40").unwrap(), HeadShape::Wedge { alpha_deg: 40.0 });
        assert_eq!(head("head = \"two-faced\"\nhead_edge = 0.25").unwrap(), HeadShape::TwoFaced { edge: 0.25 });
        let e = head("head_angle_deg = 40").unwrap_err().to_string();
        assert!(e.contains("dem.head") && e.contains("wedge"), "{e}");
        let e = head("head = \"wedge\"").unwrap_err().to_string();
        assert!(e.contains("head_angle_deg"), "{e}");
        let digest = |lines: &str| {
            crate::simulate::scene_digest(&Scene::parse(&format!("{robot}[dem]\n{lines}\n"), Path::new("s.toml")).unwrap()[0])
        };
        assert_eq!(digest("head = \"block\""), crate::simulate::scene_digest(&Scene::parse(robot, Path::new("s.toml")).unwrap()[0]));
        assert_ne!(digest("head = \"wedge\"\nhead_angle_deg = 40"), digest("head = \"wedge\"\nhead_angle_deg = 60"));
        let dem = SCENE.replace("name = \"t\"", "name = \"t\"\ntier = \"dem\"").replace("wave_efficiency = 0.5\n", "")
            + "[medium]\nname = \"glass-3mm\"\n";
        let e =
            Scene::parse(&format!("{dem}\n[dem]\nhead = \"wedge\"\nhead_angle_deg = 40\n"), Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains("robot"), "{e}");
    }

    /// `[dem] align`: a DEM scene beside the shipped media carries the medium's RFT law (for
    /// its start's heading) unless it turns alignment off; a scene without one has none, and a
    /// named law that is missing is an error naming it.
    #[test]
    fn dem_align_option() {
        let dem = SCENE.replace("name = \"t\"", "name = \"t\"\ntier = \"dem\"").replace("wave_efficiency = 0.5\n", "")
            + "[medium]\nname = \"glass-3mm\"\n";
        let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/s.toml");
        let s = &Scene::parse(&dem, &shipped).unwrap()[0];
        assert!(s.dem.align && s.medium.rft_law.is_some());
        let off = &Scene::parse(&format!("{dem}\n[dem]\nalign = false\n"), &shipped).unwrap()[0];
        assert!(!off.dem.align && off.medium.rft_law.is_none());
        assert!(Scene::parse(&dem, Path::new("/nowhere/s.toml")).unwrap()[0].medium.rft_law.is_none());
        let named = dem.replace("name = \"glass-3mm\"\n", "name = \"glass-3mm\"\nrft_law = \"no-such-law.toml\"\n");
        let e = Scene::parse(&named, Path::new("s.toml")).unwrap_err().to_string();
        assert!(e.contains("no-such-law.toml"), "{e}");
    }
}
