//! The runs the validation tests are made of. A **bed** is prepared once (`sandswim_dem::bed_store`) and kept as a
//! checkpoint with its measured φ and surface; a **trial** ([`run`]) loads it, carves room for
//! an intruder, adds the intruder and steps, recording the intruder's state and the grains' mean
//! force on it every `record_every` steps, with sampled grain snapshots. A trial checkpoints as it
//! goes (the engine and its records so far), so a killed suite resumes each trial where it was;
//! a finished trial leaves `trials/NAME.csv` (its records) and `trials/NAME.mcap` (the intruder's
//! state and forces, and grain snapshots, for Foxglove), and is read back instead of rerun.

use super::Options;
use super::Progress;
use sandswim_core::atomic_file::write_bytes_atomic;
use sandswim_dem::bed_store::BedInfo;
use sandswim_dem::checkpoint;
use sandswim_dem::engine::Engine;
use sandswim_dem::intruder::Intruder;
use sandswim_dem::vec3::{dot, sub, V3};
use sandswim_frames::mcap_writer::McapWriter;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The intruder's state at a record: time, pose, velocity, and the grains' force and torque on
/// it averaged over the steps since the last record.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Record {
    pub t: f64,
    pub pos: V3,
    pub vel: V3,
    pub force: V3,
    pub torque: V3,
    /// The part of `force` on the end faces (see [`Intruder::force_ends`]).
    #[serde(default)]
    pub force_ends: V3,
}

/// Grains near the intruder at one instant (every `stride`-th by id).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Snapshot {
    pub t: f64,
    pub id: Vec<u32>,
    pub x: Vec<f32>,
    pub y: Vec<f32>,
    pub z: Vec<f32>,
    pub radius: Vec<f32>,
}

/// When a trial ends.
#[derive(Clone, Copy, Debug)]
pub enum Until {
    Steps(usize),
    /// The intruder has stopped moving down (vertical velocity above −`slow` m/s) and `settle`
    /// steps more have passed, or `max` steps.
    Stopped {
        slow: f64,
        settle: usize,
        max: usize,
    },
}

pub struct Trial {
    /// File stem under `DIR/trials/`.
    pub name: String,
    pub bed: BedInfo,
    pub intruder: Intruder,
    pub dt: f64,
    pub until: Until,
    pub record_every: usize,
    pub snapshots: usize,
    /// Steps between checkpoints.
    pub checkpoint_every: usize,
}

#[derive(Clone, Debug, Serialize, Deserialize, Default)]
pub struct Outcome {
    /// What the trial was (bed, intruder, dt, end): records on disk made otherwise are not reused.
    pub key: String,
    pub records: Vec<Record>,
    pub snapshots: Vec<Snapshot>,
    pub particles: usize,
    pub carved: usize,
    pub steps: usize,
    pub wall_s: f64,
}

/// Partial records kept beside a trial's checkpoint.
#[derive(Serialize, Deserialize)]
struct Partial {
    step: usize,
    outcome: Outcome,
    sum: [f64; 9],
    summed: usize,
    stopped_at: Option<usize>,
}

/// Steps between a trial's checkpoints by default.
pub const CHECKPOINT_EVERY: usize = 20_000;

fn snapshot(e: &Engine, centre: V3, reach: f64, stride: u32) -> Snapshot {
    let p = &e.particles();
    let mut s = Snapshot { t: e.time(), id: vec![], x: vec![], y: vec![], z: vec![], radius: vec![] };
    for i in 0..p.len() {
        let d = sub(p.pos[i], centre);
        if p.id[i].is_multiple_of(stride) && dot(d, d) < reach * reach {
            s.id.push(p.id[i]);
            s.x.push(p.pos[i][0] as f32);
            s.y.push(p.pos[i][1] as f32);
            s.z.push(p.pos[i][2] as f32);
            s.radius.push(p.radius[i] as f32);
        }
    }
    s
}

/// Runs (or resumes, or reads back) a trial.
pub fn run(opts: &Options, trial: &Trial, progress: &mut Progress) -> Result<Outcome, crate::ExperimentError> {
    let dir = opts.dir.join("trials");
    let (csv, mcap, ck, partial_path) = (
        dir.join(format!("{}.csv", trial.name)),
        dir.join(format!("{}.mcap", trial.name)),
        dir.join(format!("{}.ck", trial.name)),
        dir.join(format!("{}.records.json", trial.name)),
    );
    let done = dir.join(format!("{}.json", trial.name));
    let key = format!("{} | {:?} | dt {:e} | {:?} | every {}", trial.bed.spec, trial.intruder, trial.dt, trial.until, trial.record_every);
    if let (Ok(text), true) = (std::fs::read_to_string(&done), csv.exists()) {
        if let Ok(o) = serde_json::from_str::<Outcome>(&text) {
            if o.key == key {
                return Ok(o);
            }
        }
    }
    let started = std::time::Instant::now();
    let resumed = match (checkpoint::load(&ck), std::fs::read_to_string(&partial_path)) {
        (Ok(e), Ok(text)) => {
            serde_json::from_str::<Partial>(&text).ok().filter(|p| p.step == e.steps() && p.outcome.key == key).map(|p| (e, p))
        }
        _ => None,
    };
    let (mut e, mut part) = match resumed {
        Some((e, p)) => {
            progress(&format!("{}: resuming from its checkpoint at step {}", trial.name, p.step));
            tracing::info!(trial = %trial.name, step = p.step, "resumed from {}", ck.display());
            (e, p)
        }
        None => {
            let mut e = checkpoint::load(&trial.bed.checkpoint)?;
            e.restart_clock(trial.dt);
            let body = trial.intruder.clone();
            let carved = e.remove_particles(|x, r| body.holds(x, r));
            e.add_intruder(body);
            let outcome = Outcome { key: key.clone(), particles: e.particles().len(), carved, ..Default::default() };
            (e, Partial { step: 0, outcome, sum: [0.0; 9], summed: 0, stopped_at: None })
        }
    };
    let total = match trial.until {
        Until::Steps(n) => n,
        Until::Stopped { max, .. } => max,
    };
    let snap_every = (total / trial.snapshots.max(1)).max(1);
    let reach = 3.0 * trial.intruder.solid.bound();
    let stride = ((e.particles().len() / 2000).max(1)) as u32;
    let mut last_report = std::time::Instant::now();
    while e.steps() < total {
        e.step();
        let b = &e.intruders()[0];
        for k in 0..3 {
            part.sum[k] += b.force[k];
            part.sum[3 + k] += b.torque[k];
            part.sum[6 + k] += b.force_ends[k];
        }
        part.summed += 1;
        if e.steps() % trial.record_every == 0 {
            let n = part.summed as f64;
            part.outcome.records.push(Record {
                t: e.time(),
                pos: b.pos,
                vel: b.vel,
                force: [part.sum[0] / n, part.sum[1] / n, part.sum[2] / n],
                torque: [part.sum[3] / n, part.sum[4] / n, part.sum[5] / n],
                force_ends: [part.sum[6] / n, part.sum[7] / n, part.sum[8] / n],
            });
            part.sum = [0.0; 9];
            part.summed = 0;
        }
        if e.steps() % snap_every == 0 {
            let s = snapshot(&e, e.intruders()[0].pos, reach, stride);
            part.outcome.snapshots.push(s);
        }
        if let Until::Stopped { slow, settle, .. } = trial.until {
            if part.stopped_at.is_none() && e.steps() > 10 && e.intruders()[0].vel[2] >= -slow {
                part.stopped_at = Some(e.steps());
            }
            if part.stopped_at.is_some_and(|s| e.steps() >= s + settle) {
                break;
            }
        }
        if e.steps() % trial.checkpoint_every.max(1) == 0 {
            part.step = e.steps();
            checkpoint::save(&e, &ck)?;
            write_bytes_atomic(&partial_path, serde_json::to_string(&part).unwrap().as_bytes())?;
        }
        if opts.stop_after.is_some_and(|n| e.steps() >= n) {
            return Err(crate::ExperimentError::Trial {
                trial: trial.name.clone(),
                message: format!("stopped at step {} (as if killed)", e.steps()),
            });
        }
        if last_report.elapsed().as_secs_f64() > 2.0 {
            last_report = std::time::Instant::now();
            progress(&format!("{}: step {} of {} ({} grains)", trial.name, e.steps(), total, e.particles().len()));
        }
    }
    let mut out = part.outcome;
    out.steps = e.steps();
    out.wall_s += started.elapsed().as_secs_f64();
    write_records(&out, trial, &csv, &mcap)?;
    write_bytes_atomic(&done, serde_json::to_string(&out).unwrap().as_bytes())?;
    let _ = std::fs::remove_file(&ck);
    let _ = std::fs::remove_file(&partial_path);
    Ok(out)
}

fn write_records(out: &Outcome, trial: &Trial, csv: &Path, mcap: &Path) -> Result<(), crate::ExperimentError> {
    let table_err = |e: String| crate::ExperimentError::Trial { trial: trial.name.clone(), message: format!("{}: {e}", csv.display()) };
    let mut table = csv::Writer::from_writer(Vec::new());
    table
        .write_record([
            "t_s",
            "x_m",
            "y_m",
            "z_m",
            "vx_m_s",
            "vy_m_s",
            "vz_m_s",
            "fx_n",
            "fy_n",
            "fz_n",
            "tx_nm",
            "ty_nm",
            "tz_nm",
            "fx_ends_n",
            "fy_ends_n",
            "fz_ends_n",
        ])
        .map_err(|e| table_err(e.to_string()))?;
    for r in &out.records {
        let v: Vec<String> = [r.t]
            .iter()
            .chain(&r.pos)
            .chain(&r.vel)
            .chain(&r.force)
            .chain(&r.torque)
            .chain(&r.force_ends)
            .map(|x| format!("{x:.9e}"))
            .collect();
        table.write_record(&v).map_err(|e| table_err(e.to_string()))?;
    }
    write_bytes_atomic(csv, &table.into_inner().map_err(|e| table_err(e.to_string()))?)?;
    let err = crate::ExperimentError::Record;
    let mut w = McapWriter::create(mcap).map_err(err)?;
    let body = w
        .add_json_channel(
            "/dem/intruder",
            "sandswim.IntruderState",
            concat!(
                r#"{"type":"object","properties":{"name":{"type":"string"},"t_s":{"type":"number"},"#,
                r#""position_m":{"type":"array"},"velocity_m_s":{"type":"array"},"force_n":{"type":"array"},"#,
                r#""torque_nm":{"type":"array"}}}"#
            ),
        )
        .map_err(err)?;
    let grains = w
        .add_json_channel(
            "/dem/particles",
            "sandswim.ParticleSnapshot",
            concat!(
                r#"{"type":"object","properties":{"t_s":{"type":"number"},"id":{"type":"array"},"#,
                r#""x_m":{"type":"array"},"y_m":{"type":"array"},"z_m":{"type":"array"},"#,
                r#""radius_m":{"type":"array"}}}"#
            ),
        )
        .map_err(err)?;
    for r in &out.records {
        let j = serde_json::json!({
            "name": trial.intruder.name, "t_s": r.t, "position_m": r.pos,
            "velocity_m_s": r.vel, "force_n": r.force, "torque_nm": r.torque
        });
        w.write_json(body, r.t, j.to_string().as_bytes()).map_err(err)?;
    }
    for s in &out.snapshots {
        let j = serde_json::json!({"t_s": s.t, "id": s.id, "x_m": s.x, "y_m": s.y, "z_m": s.z, "radius_m": s.radius});
        w.write_json(grains, s.t, j.to_string().as_bytes()).map_err(err)?;
    }
    Ok(w.finish()?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sandswim_dem::bed::{BedSpec, Packing};
    use sandswim_dem::intruder::Motion;
    use sandswim_dem::media::Medium;
    use sandswim_dem::solid::Solid;
    use sandswim_dem::vec3;

    /// A trial killed after a checkpoint resumes from it and ends with the records, snapshots
    /// and files of a trial never stopped; a finished trial is read back, not rerun.
    #[test]
    fn a_killed_trial_resumes_with_identical_records() {
        let dir = tempfile::tempdir().unwrap();
        let m = Medium::plastic_6mm();
        let spec = BedSpec::new(m.clone(), [0.06, 0.05], 0.05, Packing::Poured, m.default_dt(), 3);
        let once = Options { quick: true, dir: dir.path().join("once"), stop_after: None, seed: crate::validation::SEED };
        let bed_info = sandswim_dem::bed_store::bed(&once.beds(), "b", &spec, &mut |_| {}).unwrap();
        let mut plate = Intruder::new(
            "plate",
            Solid::cuboid([0.006, 0.02, 0.015]),
            [0.015, 0.025, bed_info.surface_z - 0.02],
            vec3::IDENTITY,
            m.particle_body,
            Motion::Prescribed,
        );
        plate.vel = [0.05, 0.0, 0.0];
        let trial = Trial {
            name: "drag".into(),
            bed: bed_info.clone(),
            intruder: plate,
            dt: m.default_dt(),
            until: Until::Steps(900),
            record_every: 50,
            snapshots: 3,
            checkpoint_every: 300,
        };
        let whole = run(&once, &trial, &mut |_| {}).unwrap();
        assert_eq!(whole.records.len(), 18);
        assert!(whole.records.iter().any(|r| r.force[0] < 0.0), "the plate meets the grains");

        // The same bed, copied; the trial killed at step 700 (its checkpoint at 600).
        let killed_dir = dir.path().join("killed");
        std::fs::create_dir_all(killed_dir.join("beds")).unwrap();
        std::fs::copy(&bed_info.checkpoint, killed_dir.join("beds/b.ck")).unwrap();
        let bed2 = BedInfo { checkpoint: killed_dir.join("beds/b.ck"), ..bed_info };
        let trial2 = Trial { bed: bed2, ..trial };
        let killed = Options { quick: true, dir: killed_dir.clone(), stop_after: Some(700), seed: crate::validation::SEED };
        let err = run(&killed, &trial2, &mut |_| {}).err().unwrap().to_string();
        assert!(err.contains("stopped at step 700"), "{err}");
        assert!(
            killed_dir.join("trials/drag.ck").exists() && !killed_dir.join("trials/drag.csv").exists(),
            "nothing finished is left looking complete"
        );
        let mut said = Vec::new();
        let resumed = run(&Options { stop_after: None, ..killed }, &trial2, &mut |m| said.push(m.to_owned())).unwrap();
        assert!(said.iter().any(|m| m.contains("resuming from its checkpoint at step 600")), "{said:?}");
        assert_eq!(resumed.records, whole.records);
        assert_eq!(resumed.snapshots, whole.snapshots);
        assert_eq!(
            std::fs::read(killed_dir.join("trials/drag.csv")).unwrap(),
            std::fs::read(dir.path().join("once/trials/drag.csv")).unwrap()
        );
        assert!(!killed_dir.join("trials/drag.ck").exists(), "the checkpoint goes once the trial is done");
    }
}
