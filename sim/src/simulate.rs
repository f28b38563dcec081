//! Scenes to run folders: place the body over time with the scene's tier, render each view,
//! write frames, `truth.json` and (last) `run.toml` in the run-folder format (docs/usage.md, "Run folders").

use crate::centre_line::CentreLine;
use crate::error::SimError;
use crate::kinematic::{place, Pose};
use crate::render::xray::resample;
use crate::render::xray::{distort_point, MediumLook};
use crate::render::{Camera, Overhead, Visible, XrayDorsal, XraySagittal};
use crate::scene::{Scene, Tier, ViewSpec};
use crate::truth::{wave_geometry, MarkerTracks, MidlineColumns, Truth};
use rayon::prelude::*;
use sandswim_core::atomic_file::write_bytes_atomic;
use sandswim_frames::{Frame, RunWriter, VideoEncoder, View};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The body's motion over a scene: poses at the frame times and each joint's depth.
pub struct Motion {
    pub poses: Vec<Pose>,
    pub depth_mm: Vec<Vec<f64>>,
    pub amplitude_mm: f64,
    pub wavelength_mm: f64,
    pub speed_mm_s: f64,
    /// The speed over every whole cycle from the start, as the frames show it: `speed_mm_s`
    /// but for a DEM run's start from rest, which `speed_mm_s` leaves out.
    pub speed_over_run_mm_s: f64,
    pub heading_rad: f64,
    /// World point at the middle of the path (cameras centre on it).
    pub centre_mm: [f64; 2],
    /// Grains simulated (0 for the kinematic and RFT tiers) and the wall time of the motion (s).
    pub particles: usize,
    /// Grains simulated at a time (the DEM's moving window), on average.
    pub active_particles: f64,
    pub wall_s: f64,
    /// The DEM's wall time in parts, and how sound its contacts were.
    pub cost: Option<crate::truth::DemCost>,
    pub health: Option<crate::truth::DemHealth>,
    pub vertical: Option<crate::truth::DemVertical>,
    /// The body's tightest bend over a cycle of its gait ([`crate::bend`]).
    pub bend: crate::bend::Bend,
    /// What the run's log should warn of (a body folding onto itself, crushed grains).
    pub notes: Vec<String>,
}

/// Places the scene's body at its frame times with the scene's tier (not the DEM tier, which
/// needs an output folder: [`motion_in`]).
pub fn motion(scene: &Scene) -> Result<Motion, SimError> {
    motion_in(scene, None, &mut |_| {})
}

/// [`motion`] for a run under `out`: the DEM tier keeps its beds in `out/beds/` (reused by
/// later runs) and writes the body's records to `out/SCENE[/LABEL]/trajectory.{mcap,csv}`; its
/// progress goes to `progress`.
pub fn motion_in(scene: &Scene, out: Option<&Path>, progress: &mut sandswim_core::Progress) -> Result<Motion, SimError> {
    let started = std::time::Instant::now();
    let (amplitude_mm, wavelength_mm) = wave_geometry(&scene.body, &scene.gait);
    let bend = crate::bend::tightest_bend(&scene.body, &scene.gait, 64);
    let heading_rad = scene.heading_deg.to_radians();
    let dir = [heading_rad.cos(), heading_rad.sin()];
    let (poses, speed_mm_s) = match scene.tier {
        Tier::Kinematic => {
            let speed_mm_s = scene.wave_efficiency * scene.gait.frequency_hz() * wavelength_mm;
            (place(&scene.body, &scene.gait, scene.recoil, speed_mm_s, heading_rad, [0.0, 0.0], &scene.times()), speed_mm_s)
        }
        Tier::Rft => {
            let law = scene.medium.rft_law.as_ref().expect("an rft scene carries its force law");
            let (poses, swim) =
                crate::rft::swimmer::place(&scene.body, &scene.gait, law, scene.rft, heading_rad, [0.0, 0.0], &scene.times())
                    .map_err(|e| e.in_scene(&scene.path))?;
            (poses, swim.forward_speed_mm_s)
        }
        Tier::Dem => {
            let out = out.ok_or_else(|| SimError::Tier {
                scene: Some(scene.path.clone()),
                message: "the dem tier needs an output folder for its beds".into(),
            })?;
            let mut notes = Vec::new();
            if bend.folds() {
                progress(&format!("warning: {}", bend.warning()));
                notes.push(format!("{}: {}", scene.path.display(), bend.warning()));
            }
            let dem = dem_swim(scene, out, progress)?;
            if dem.crushed_s > 0.0 {
                notes.push(format!(
                    "{} {}: grains were crushed against the body for {:.0} ms of its {:.0} ms (overlaps up to {:.0} % of a grain's radius, \
                        past the {:.0} % that carries {:.0} times the grain's weight: loads a grain caught between closing surfaces takes, \
                        not one the bed presses on the body): its forces, path and η are not sound",
                    scene.name,
                    scene.label,
                    1e3 * dem.crushed_s,
                    1e3 * scene.duration_s,
                    100.0 * dem.peak_overlap,
                    100.0 * dem.crushing_overlap,
                    crate::dem_tier::crush::crushing_load_in_weights()
                ));
            }
            let whole = dem.centre_per_cycle.len() - 1;
            let from = crate::dem_tier::swimmer::steady_from_cycle(whole);
            let poses = crate::rft::swimmer::poses_on_path(
                &scene.body,
                &scene.gait,
                &dem.frame_path,
                dem.centre_per_cycle[from],
                dem.centre_per_cycle[whole],
                heading_rad,
                [0.0, 0.0],
                &scene.times(),
            );
            let (particles, active, wall_s) = (dem.particles, dem.mean_active_particles, dem.wall_s);
            let speed = dem.forward_speed_mm_s;
            write_dem_records(&dem, &out.join(&scene.name).join(&scene.label))?;
            let mut m = finish(scene, poses, speed, amplitude_mm, wavelength_mm, heading_rad, dir, bend, started)?;
            if scene.dem.free.any() {
                m.depth_mm = free_depths(&scene.body, &m.poses, &dem.records, dir, &scene.times());
                m.vertical = Some(crate::truth::DemVertical {
                    depth_per_cycle_mm: dem.depth_per_cycle_mm.clone(),
                    rise_per_cycle_mm: dem.rise_per_cycle_mm,
                    pitch_change_per_cycle_deg: dem.pitch_change_per_cycle_deg,
                    pitch_deg: dem.pitch_deg,
                });
            }
            m.speed_over_run_mm_s = dem.forward_speed_over_run_mm_s;
            m.particles = particles;
            m.active_particles = active;
            m.wall_s = wall_s;
            m.cost = Some(dem.cost);
            m.health = Some(crate::truth::DemHealth {
                peak_overlap_to_radius: dem.peak_overlap,
                crushing_overlap_to_radius: dem.crushing_overlap,
                crushed_s: dem.crushed_s,
            });
            m.notes = notes;
            return Ok(m);
        }
    };
    finish(scene, poses, speed_mm_s, amplitude_mm, wavelength_mm, heading_rad, dir, bend, started)
}

/// Each pose's joints' depths (mm) for a body free in the vertical plane: the centre of mass's
/// depth and the pitch the swim recorded (linear between records), each joint lower by its
/// distance ahead of the centre of mass along the travel direction `dir` times the sine of the
/// pitch (nose down positive).
fn free_depths(
    body: &crate::body::Body,
    poses: &[crate::kinematic::Pose],
    records: &[crate::dem_tier::swimmer::Record],
    dir: [f64; 2],
    times: &[f64],
) -> Vec<Vec<f64>> {
    let at = |t: f64| {
        let k = records.partition_point(|r| r.t <= t).clamp(1, records.len().max(2) - 1);
        let (p, q) = (&records[k - 1], &records[k.min(records.len() - 1)]);
        let u = if q.t > p.t { ((t - p.t) / (q.t - p.t)).clamp(0.0, 1.0) } else { 0.0 };
        (1e3 * (p.depth + u * (q.depth - p.depth)), p.pitch_deg + u * (q.pitch_deg - p.pitch_deg))
    };
    let total: f64 = body.segment_mass_g.iter().sum();
    poses
        .iter()
        .zip(times)
        .map(|(pose, &t)| {
            let (depth, pitch) = if records.is_empty() { (f64::NAN, 0.0) } else { at(t) };
            // The centre of mass: each segment's mass at its middle.
            let mut com = [0.0; 2];
            for (i, m) in body.segment_mass_g.iter().enumerate() {
                let (a, b) = (pose.joints[i], pose.joints[i + 1]);
                com[0] += m * (a[0] + b[0]) / 2.0 / total;
                com[1] += m * (a[1] + b[1]) / 2.0 / total;
            }
            let sin = pitch.to_radians().sin();
            pose.joints.iter().map(|j| depth + ((j[0] - com[0]) * dir[0] + (j[1] - com[1]) * dir[1]) * sin).collect()
        })
        .collect()
}

/// The DEM tier's swim of a scene.
pub fn dem_swim(
    scene: &Scene,
    cache: &Path,
    progress: &mut sandswim_core::Progress,
) -> Result<crate::dem_tier::swimmer::DemSwim, SimError> {
    use sandswim_dem::bed::Packing;
    let err = |e: SimError| e.in_scene(&scene.path);
    let mut medium = sandswim_dem::media::Medium::by_name(&scene.medium.name)
        .ok_or_else(|| err(SimError::tier(format!("no DEM medium `{}`", scene.medium.name))))?;
    if let Some(mu) = scene.dem.mu_pb {
        medium.particle_body.mu = mu;
    }
    if let Some(mu) = scene.dem.mu_pp {
        medium.particle_particle.mu = mu;
    }
    medium.set_tangential(scene.dem.friction);
    let packing = match scene.medium.packing.as_str() {
        "loose" => Packing::Loose,
        "close" => Packing::Close,
        _ => Packing::Poured,
    };
    let mut setup =
        crate::dem_tier::swimmer::Setup::new(medium, packing, 1e-3 * scene.depth_mm, scene.duration_s * scene.gait.frequency_hz());
    if let Some(m) = scene.dem.margin_mm {
        setup.margin = 1e-3 * m;
    }
    setup.travel_allowance = scene.dem.travel_allowance;
    setup.bed_mu_pp = scene.dem.bed_mu_pp;
    setup.dt = scene.dem.dt_s;
    setup.seed = scene.dem.seed;
    setup.window = scene.dem.window;
    setup.joint_caps = scene.dem.joint_caps;
    setup.taper = scene.dem.taper;
    setup.free = scene.dem.free;
    setup.head = scene.dem.head;
    match (&scene.medium.rft_law, scene.dem.align) {
        (Some(law), true) => {
            setup.travel_turn = crate::dem_tier::swimmer::predicted_travel_turn(&scene.body, &scene.gait, law, scene.rft).map_err(err)?;
            progress(&format!(
                "DEM swim: started turned {:.1}° from its mean axis, so that it travels along the bed (the {} RFT law's heading)",
                -setup.travel_turn.to_degrees(),
                scene.medium.name
            ));
        }
        (None, true) => {
            progress(&format!("DEM swim: no RFT law for {} to predict its heading: started along its mean axis", scene.medium.name))
        }
        _ => {}
    }
    crate::dem_tier::swimmer::swim(&scene.body, &scene.gait, &setup, cache, progress).map_err(err)
}

/// `trajectory.mcap` and `trajectory.csv` beside a DEM scene's view folders: the body's centre
/// of mass, yaw and the grains' force and torque on it, every record.
fn write_dem_records(dem: &crate::dem_tier::swimmer::DemSwim, dir: &Path) -> Result<(), SimError> {
    use sandswim_frames::mcap_writer::McapWriter;
    std::fs::create_dir_all(dir).map_err(|e| SimError::Io(sandswim_core::FileError::new(dir.to_owned(), e)))?;
    let table = dir.join("trajectory.csv");
    let csv_err = |e: csv::Error| SimError::Table { path: table.clone(), message: e.to_string() };
    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record([
        "t_s",
        "com_x_m",
        "com_y_m",
        "yaw_rad",
        "fx_n",
        "fy_n",
        "fz_n",
        "torque_z_nm",
        "peak_overlap_to_radius",
        "depth_m",
        "pitch_deg",
    ])
    .map_err(csv_err)?;
    for r in &dem.records {
        csv.write_record([
            format!("{:.6}", r.t),
            format!("{:.9e}", r.com[0]),
            format!("{:.9e}", r.com[1]),
            format!("{:.9e}", r.yaw),
            format!("{:.6e}", r.force[0]),
            format!("{:.6e}", r.force[1]),
            format!("{:.6e}", r.force[2]),
            format!("{:.6e}", r.torque_z),
            format!("{:.4e}", r.peak_overlap),
            format!("{:.9e}", r.depth),
            format!("{:.6}", r.pitch_deg),
        ])
        .map_err(csv_err)?;
    }
    let bytes = csv.into_inner().map_err(|e| SimError::Table { path: table.clone(), message: e.to_string() })?;
    write_bytes_atomic(&table, &bytes)?;
    let segments = dir.join("segments.csv");
    write_bytes_atomic(&segments, crate::dem_tier::segment_drag::to_csv(&dem.segment_drags).as_bytes())?;
    let path = dir.join("trajectory.mcap");
    let mut w = McapWriter::create(&path)?;
    let ch = w.add_json_channel(
        "/dem/swimmer",
        "sandswim.SwimmerState",
        concat!(
            r#"{"type":"object","properties":{"t":{"type":"number"},"com":{"type":"array"},"#,
            r#""yaw":{"type":"number"},"force":{"type":"array"},"torque_z":{"type":"number"},"#,
            r#""peak_overlap":{"type":"number"}}}"#
        ),
    )?;
    for r in &dem.records {
        w.write_json(ch, r.t, serde_json::to_string(r).expect("a record serialises").as_bytes())?;
    }
    w.finish()?;
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn finish(
    scene: &Scene,
    poses: Vec<crate::kinematic::Pose>,
    speed_mm_s: f64,
    amplitude_mm: f64,
    wavelength_mm: f64,
    heading_rad: f64,
    dir: [f64; 2],
    bend: crate::bend::Bend,
    started: std::time::Instant,
) -> Result<Motion, SimError> {
    let half = speed_mm_s * scene.duration_s / 2.0;
    let centre_mm = [half * dir[0], half * dir[1]];
    // The path dives at the entry angle from where the head starts, down to the swimming depth.
    let head0 = poses[0].joints[0][0] * dir[0] + poses[0].joints[0][1] * dir[1];
    let tan = scene.entry_angle_deg.to_radians().tan();
    let rest = -scene.body.height_mm / 2.0;
    let depth_at = |p: &[f64; 2]| {
        if scene.entry_angle_deg == 0.0 {
            scene.depth_mm
        } else {
            let along = p[0] * dir[0] + p[1] * dir[1];
            ((along - head0) * tan).clamp(rest, scene.depth_mm)
        }
    };
    let depth_mm = poses.iter().map(|p| p.joints.iter().map(depth_at).collect()).collect();
    Ok(Motion {
        poses,
        depth_mm,
        amplitude_mm,
        wavelength_mm,
        speed_mm_s,
        speed_over_run_mm_s: speed_mm_s,
        heading_rad,
        centre_mm,
        particles: 0,
        active_particles: 0.0,
        wall_s: started.elapsed().as_secs_f64(),
        cost: None,
        health: None,
        vertical: None,
        bend,
        notes: Vec::new(),
    })
}

/// What `simulate` wrote.
pub struct Written {
    pub runs: Vec<PathBuf>,
    pub notes: Vec<String>,
    /// Whether the runs were kept from an earlier run of the same scene, not run again.
    pub kept: bool,
}

enum Renderer {
    Dorsal(XrayDorsal),
    Sagittal(XraySagittal),
    Overhead(Overhead),
    Visible(Visible),
}

/// Writes one run folder per view of `scene` under `out`; `tick` is called per frame written.
/// A view in a video format is encoded by `video` (the binary passes OpenCV's; None: such a
/// view is an error).
pub fn simulate(
    scene: &Scene,
    out: &Path,
    video: Option<&'static dyn VideoEncoder>,
    tick: &(dyn Fn() + Sync),
) -> Result<Written, SimError> {
    simulate_with(scene, out, video, tick, &mut |_| {}, false)
}

/// [`simulate`], the DEM tier's progress told to `progress`. A DEM run (minutes to an hour)
/// whose every view folder already holds the truth of this very scene is kept, not run again,
/// unless `force`: a long sweep stopped part-way goes on where it stopped.
pub fn simulate_with(
    scene: &Scene,
    out: &Path,
    video: Option<&'static dyn VideoEncoder>,
    tick: &(dyn Fn() + Sync),
    progress: &mut sandswim_core::Progress,
    force: bool,
) -> Result<Written, SimError> {
    let base = if scene.label.is_empty() { out.join(&scene.name) } else { out.join(&scene.name).join(&scene.label) };
    if scene.tier == Tier::Dem && !force {
        if let Some(runs) = kept_runs(scene, &base) {
            progress(&format!("{}: kept from an earlier run of the same scene (--force runs it again)", base.display()));
            return Ok(Written { runs, notes: Vec::new(), kept: true });
        }
    }
    let m = motion_in(scene, Some(out), progress)?;
    let mut written = Written { runs: Vec::new(), notes: m.notes.clone(), kept: false };
    for spec in &scene.views {
        let dir = base.join(spec.view.name());
        let note = write_view(scene, &m, spec, &dir, video, tick)?;
        written.notes.extend(note);
        written.runs.push(dir);
    }
    Ok(written)
}

/// The side view's measures from the body's true stations at every frame: position along the
/// heading and depth below the surface.
fn side_view_truth(scene: &Scene, m: &Motion) -> sandswim_fitting::side_view::SideMeasures {
    let dir = [m.heading_rad.cos(), m.heading_rad.sin()];
    let times = scene.times();
    let frames: Vec<sandswim_fitting::side_view::SideFrame> = m
        .poses
        .iter()
        .zip(&m.depth_mm)
        .zip(&times)
        .map(|((pose, depth), &t_s)| {
            let line = CentreLine::of(&scene.body, &pose.joints).stations(scene.stations);
            let z = resample(depth, line.len());
            sandswim_fitting::side_view::SideFrame {
                t_s,
                along_mm: line.iter().map(|p| p[0] * dir[0] + p[1] * dir[1]).collect(),
                depth_mm: z,
                ends_at_surface: false,
            }
        })
        .collect();
    // The half width at half maximum of the body's elliptical section seen side-on (√¾ of its
    // half-height), as `process` reads it from the image.
    let mut m = sandswim_fitting::side_view::measure(&frames, 0.75f64.sqrt() * scene.body.height_mm / 2.0);
    // The time to bury itself, which a measurement estimates: from the snout's crossing of the
    // surface to the tail tip's, each interpolated between frames.
    let crossing = |tip: fn(&[f64]) -> f64| {
        frames.windows(2).find_map(|w| {
            let (a, b) = (tip(&w[0].depth_mm), tip(&w[1].depth_mm));
            (a <= 0.0 && b > 0.0).then(|| w[0].t_s + (w[1].t_s - w[0].t_s) * -a / (b - a))
        })
    };
    let snout = crossing(|d| d[0]);
    let tail = crossing(|d| d[d.len() - 1]);
    m.time_to_bury_s = match (snout, tail) {
        (Some(a), Some(b)) if b >= a => b - a,
        _ => f64::NAN,
    };
    m
}

/// A digest of everything a scene sets (not where its file lies): a run's `truth.json` keeps
/// it, so a later `simulate` knows the run as this scene's (FNV-1a over the parsed scene).
pub fn scene_digest(scene: &Scene) -> String {
    let mut s = scene.clone();
    s.path = PathBuf::new();
    s.tier_reason = None;
    let text = format!("{s:?}");
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The run folders of `scene` under `base` when every view's `truth.json` is there and was
/// written for this scene (its digest), None otherwise.
pub(crate) fn kept_runs(scene: &Scene, base: &Path) -> Option<Vec<PathBuf>> {
    let digest = scene_digest(scene);
    scene
        .views
        .iter()
        .map(|spec| {
            let dir = base.join(spec.view.name());
            let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("truth.json")).ok()?).ok()?;
            (truth["scene_digest"].as_str() == Some(digest.as_str())).then_some(dir)
        })
        .collect()
}

fn write_view(
    scene: &Scene,
    m: &Motion,
    spec: &ViewSpec,
    dir: &Path,
    video: Option<&'static dyn VideoEncoder>,
    tick: &(dyn Fn() + Sync),
) -> Result<Option<String>, SimError> {
    let camera = Camera {
        width: spec.width,
        height: spec.height,
        mm_per_px: spec.mm_per_px,
        centre_mm: [m.centre_mm[0] + spec.offset_mm[0], m.centre_mm[1] + spec.offset_mm[1]],
    };
    let look = MediumLook { grain_mm: scene.medium.grain_mm, packing_fraction: scene.medium.packing_fraction };
    let renderer = match spec.view {
        View::XrayDorsal => Renderer::Dorsal(XrayDorsal::new(camera, spec.xray.clone(), look, scene.seed)),
        View::XraySagittal => Renderer::Sagittal(XraySagittal::new(camera, spec.xray.clone(), look, m.heading_rad, scene.seed)),
        View::Overhead => Renderer::Overhead(Overhead::new(camera, spec.overhead.clone(), scene.medium.grain_mm, scene.seed)),
        View::Visible => Renderer::Visible(Visible::new(camera, spec.visible.clone(), &scene.body, scene.seed)),
    };
    let body = &scene.body;
    let n = m.poses.len();
    let mut run_toml = run_toml(scene, m, spec);
    if let (Renderer::Dorsal(r), true) = (&renderer, spec.xray.pincushion_k1 != 0.0) {
        // Distorted frames come with the grid image that lets ingest undo the distortion.
        let pitch_mm = ((spec.width.min(spec.height) as f64 * 0.07 * spec.mm_per_px) * 10.0).round() / 10.0;
        let img = r.calibration_image(9, 6, pitch_mm);
        std::fs::create_dir_all(dir).map_err(|e| SimError::Io(sandswim_core::FileError::new(dir.to_owned(), e)))?;
        let png = sandswim_frames::mcap_writer::encode_png(&img)
            .map_err(|message| SimError::Encode { what: "the calibration image", message: message.to_string() })?;
        write_bytes_atomic(&dir.join("calibration.png"), &png)?;
        run_toml = run_toml.replace(&format!("mm_per_px = {}\n", spec.mm_per_px), "");
        run_toml.push_str(&format!(
            "\n[calibration]\nimage = \"calibration.png\"\npattern = \"chessboard\"\ncolumns = 9\nrows = 6\npitch_mm = {pitch_mm}\n"
        ));
    }
    let mut writer = RunWriter::create(dir, spec.format, scene.fps, &run_toml)?.with_video(video);
    let mut mid = MidlineColumns::default();
    let mut markers = MarkerTracks::default();
    let mut in_view = 0;
    let (w, h) = (spec.width as f64, spec.height as f64);
    let fov = spec.xray.field_of_view * w.min(h) / 2.0;
    for (i, pose) in m.poses.iter().enumerate() {
        let line = CentreLine::of(body, &pose.joints);
        let px: Vec<[f64; 2]> = match &renderer {
            Renderer::Sagittal(r) => {
                let depth = resample(&m.depth_mm[i], line.points.len());
                let points = line.points.iter().zip(&depth).map(|(&p, &z)| r.to_px(p, z)).collect();
                CentreLine { points, s_mm: line.s_mm.clone() }.stations(scene.stations)
            }
            _ => line.map(|p| camera.to_px(p)).stations(scene.stations),
        };
        let margin = camera.len_px(body.max_width_mm) / 2.0 + 1.0;
        let visible = px.iter().all(|p| {
            let inside = p[0] >= margin && p[1] >= margin && p[0] <= w - 1.0 - margin && p[1] <= h - 1.0 - margin;
            let view_px =
                if spec.xray.pincushion_k1 != 0.0 { distort_point(*p, w as usize, h as usize, spec.xray.pincushion_k1) } else { *p };
            let r = ((view_px[0] - (w - 1.0) / 2.0).powi(2) + (view_px[1] - (h - 1.0) / 2.0).powi(2)).sqrt();
            inside && (matches!(spec.view, View::Overhead | View::Visible) || spec.xray.field_of_view == 0.0 || r <= fov - margin)
        });
        in_view += visible as usize;
        mid.push_frame(i, pose.t_s, &px, body.length_mm, spec.mm_per_px, visible);
        if let Renderer::Overhead(r) = &renderer {
            for (mk, p) in body.markers.iter().filter(|mk| mk.height_mm > body.height_mm).zip(r.marker_px(body, pose)) {
                markers.frame.push(i);
                markers.name.push(mk.name.clone());
                markers.x_px.push(p[0]);
                markers.y_px.push(p[1]);
            }
        }
    }
    // Frames are rendered in parallel, in batches, and written in order.
    for start in (0..n).step_by(64) {
        let end = (start + 64).min(n);
        let frames: Vec<Frame> = (start..end)
            .into_par_iter()
            .map(|i| {
                let pose = &m.poses[i];
                let f = match &renderer {
                    Renderer::Dorsal(r) => r.render(i, body, pose, &m.depth_mm[i]),
                    Renderer::Sagittal(r) => r.render(i, body, pose, &m.depth_mm[i]),
                    Renderer::Overhead(r) => r.render(i, body, pose),
                    Renderer::Visible(r) => r.render(i, body, pose),
                };
                tick();
                f
            })
            .collect();
        for f in &frames {
            writer.write(f)?;
        }
    }
    let cycles = scene.duration_s * scene.gait.frequency_hz();
    let mut settings = BTreeMap::new();
    settings.insert("xray".to_string(), serde_json::to_value(&spec.xray).unwrap_or_default());
    settings.insert("overhead".to_string(), serde_json::to_value(&spec.overhead).unwrap_or_default());
    settings.insert("visible".to_string(), serde_json::to_value(&spec.visible).unwrap_or_default());
    settings.insert("offset_mm".to_string(), serde_json::json!(spec.offset_mm));
    settings.insert("seed".to_string(), serde_json::json!(scene.seed));
    let truth = Truth {
        scene_digest: scene_digest(scene),
        run: dir.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
        view: spec.view.name().to_string(),
        frames: n,
        frames_in_view: in_view,
        duration_s: scene.duration_s,
        cycles,
        amplitude_mm: m.amplitude_mm,
        wavelength_mm: m.wavelength_mm,
        amplitude_to_wavelength: m.amplitude_mm / m.wavelength_mm,
        frequency_hz: scene.gait.frequency_hz(),
        wave_speed_mm_s: scene.gait.frequency_hz() * m.wavelength_mm,
        forward_speed_mm_s: m.speed_mm_s,
        forward_speed_bl_per_cycle: m.speed_mm_s / (scene.gait.frequency_hz() * body.length_mm),
        wave_efficiency: m.speed_mm_s / (scene.gait.frequency_hz() * m.wavelength_mm),
        forward_speed_over_run_mm_s: m.speed_over_run_mm_s,
        wave_efficiency_over_run: m.speed_over_run_mm_s / (scene.gait.frequency_hz() * m.wavelength_mm),
        periods_on_body: scene.gait.periods_on_body(),
        body_length_mm: body.length_mm,
        segments: body.segments(),
        tier: scene.tier.name().to_string(),
        particles: m.particles,
        active_particles: m.active_particles,
        model_wall_s: m.wall_s,
        model_cost: m.cost,
        model_health: m.health,
        model_vertical: m.vertical.clone(),
        tightest_bend_to_half_width: Some(m.bend.ratio()).filter(|r| r.is_finite()),
        mm_per_px: spec.mm_per_px,
        heading_deg: scene.heading_deg,
        depth_mm: scene.depth_mm,
        side_view: side_view_truth(scene, m),
        gait: scene.gait.name().to_string(),
        beta0_deg: match scene.gait {
            crate::gait::Gait::Serpenoid { beta0_rad, .. } | crate::gait::Gait::StandingWave { beta0_rad, .. } => {
                Some(beta0_rad.to_degrees())
            }
            _ => None,
        },
        coordinates: "undistorted image pixels (origin top-left, x right, y down)",
        settings,
        midlines: mid,
        markers,
    };
    // The frames first: a truth.json marks a finished run (what a kept DEM run is known by).
    writer.finish()?;
    write_bytes_atomic(&dir.join("truth.json"), &serde_json::to_vec(&truth).expect("truth serialises"))?;
    Ok((in_view < n).then(|| format!("{}: the body is fully in view in {in_view} of {n} frames", dir.display())))
}

fn run_toml(scene: &Scene, m: &Motion, spec: &ViewSpec) -> String {
    let mut t = String::new();
    t.push_str(&format!("# Written by `sandswim simulate {}`: a synthetic run with known truth (truth.json).\n", scene.path.display()));
    t.push_str(&format!(
        "fps = {}\nmm_per_px = {}\nview = \"{}\"\nbody_length_mm = {}\n",
        scene.fps,
        spec.mm_per_px,
        spec.view.name(),
        scene.body.length_mm
    ));
    if spec.view == View::Overhead {
        // λ is not visible overhead: the experimenters supply it, as from the robot's calibration.
        t.push_str(&format!("wavelength_mm = {:.3}\nmarkers = [\"head\", \"tail\"]\n", m.wavelength_mm));
    }
    let mut meta: BTreeMap<String, String> = BTreeMap::new();
    meta.insert("scene".into(), scene.name.clone());
    meta.insert("subject".into(), format!("sim:{}", scene.body.kind.name()));
    meta.insert("tier".into(), scene.tier.name().into());
    if let Some(why) = &scene.tier_reason {
        meta.insert("tier_chosen".into(), format!("auto: {why}"));
    }
    if scene.tier == Tier::Rft {
        meta.insert("head".into(), if scene.rft.flat_head { "flat" } else { "tapered" }.into());
        meta.insert("limbs".into(), if scene.rft.limbs { "out" } else { "along" }.into());
    }
    meta.insert("recoil".into(), format!("{:?}", scene.recoil).to_lowercase());
    meta.insert("gait".into(), scene.gait.name().into());
    meta.insert("medium".into(), scene.medium.name.clone());
    meta.insert("packing".into(), scene.medium.packing.clone());
    meta.insert("packing_fraction".into(), scene.medium.packing_fraction.to_string());
    meta.insert("seed".into(), scene.seed.to_string());
    if !scene.label.is_empty() {
        meta.insert("trial".into(), scene.label.clone());
    }
    if spec.view == View::XraySagittal {
        // A side view does not show the lateral wave: its frequency comes with it, as an
        // experimenter takes it from the dorsal view, for the vertical displacement per cycle.
        meta.insert("frequency_hz".into(), scene.gait.frequency_hz().to_string());
    }
    for (k, v) in &scene.metadata {
        meta.insert(k.clone(), v.clone());
    }
    for (k, v) in meta {
        let key = if k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') { k } else { format!("{k:?}") };
        t.push_str(&format!("{key} = {v:?}\n"));
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEM: &str = "name = \"k\"\nbody = \"sandfish\"\ntier = \"dem\"\ncycles = 2\nfps = 50\n[gait]\nkind \
        = \"traveling-wave\"\namplitude_to_wavelength = 0.2\nperiods_on_body = 1.0\nfrequency_hz = 2.0\n[medium]\nname \
        = \"glass-3mm\"\n[[view]]\nkind = \"xray-dorsal\"\nwidth = 64\nheight = 64\nmm_per_px = 4\n[[view]]\nkind \
        = \"xray-sagittal\"\nwidth = 64\nheight = 64\nmm_per_px = 4\n";

    /// A finished DEM run is known by its views' truth.json of the same scene digest; another
    /// scene, a missing view or a run without a digest is not kept.
    #[test]
    fn finished_dem_runs_are_kept_by_their_scene() {
        let scene = &Scene::parse(DEM, Path::new("/a/k.toml")).unwrap()[0];
        let elsewhere = &Scene::parse(DEM, Path::new("/b/k.toml")).unwrap()[0];
        let other = &Scene::parse(&DEM.replace("frequency_hz = 2.0", "frequency_hz = 3.0"), Path::new("/a/k.toml")).unwrap()[0];
        assert_eq!(scene_digest(scene), scene_digest(elsewhere), "where the file lies does not count");
        assert_ne!(scene_digest(scene), scene_digest(other));
        let tmp = tempfile::tempdir().unwrap();
        let base = tmp.path().join("k");
        let write = |view: &str, digest: &str| {
            let dir = base.join(view);
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(dir.join("truth.json"), format!("{{\"scene_digest\": \"{digest}\"}}")).unwrap();
        };
        write("xray-dorsal", &scene_digest(scene));
        assert!(kept_runs(scene, &base).is_none(), "one view still to render");
        write("xray-sagittal", "0123");
        assert!(kept_runs(scene, &base).is_none(), "a view of another scene");
        write("xray-sagittal", &scene_digest(scene));
        assert_eq!(kept_runs(scene, &base).unwrap(), vec![base.join("xray-dorsal"), base.join("xray-sagittal")]);
        assert!(kept_runs(other, &base).is_none());
        // simulate keeps them without running anything (a run would take minutes and a bed).
        let w = simulate_with(scene, tmp.path(), None, &|| {}, &mut |_| {}, false).unwrap();
        assert_eq!(w.runs.len(), 2);
        assert!(w.kept && w.notes.is_empty(), "{:?}", w.notes);
    }
}
