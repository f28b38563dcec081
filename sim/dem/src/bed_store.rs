//! Prepared beds kept on disk: a bed is prepared once ([`bed()`]) and kept as a checkpoint with
//! its measured φ and surface, and loaded instead of prepared again when its spec is the same.

use crate::bed::{self, BedSpec};
use crate::checkpoint;
use crate::DemError;
use sandswim_core::atomic_file::write_bytes_atomic;
use sandswim_core::Progress;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A prepared bed on disk.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BedInfo {
    pub name: String,
    /// The preparation's parameters, as text: a bed on disk prepared otherwise is prepared again.
    pub spec: String,
    pub particles: usize,
    /// Box floor (x, y), m.
    pub floor: [f64; 2],
    pub phi: f64,
    /// The standard error of `phi` (from eight columns of its box; `None` in a bed kept before it was
    /// measured, which is prepared again).
    #[serde(default)]
    pub phi_se: Option<f64>,
    pub surface_z: f64,
    pub steps: usize,
    pub wall_s: f64,
    pub checkpoint: PathBuf,
}

fn describe(spec: &BedSpec) -> String {
    format!("protocol {} {:?}", bed::PROTOCOL, spec)
}

/// The bed `name` prepared by `spec`, from the folder `dir` when it is there already.
pub fn bed(dir: &Path, name: &str, spec: &BedSpec, progress: &mut Progress) -> Result<BedInfo, DemError> {
    // A bed that failed in this process fails again the same way (the engine is deterministic):
    // say so at once instead of preparing it again.
    static FAILED: std::sync::Mutex<Vec<(PathBuf, String, String)>> = std::sync::Mutex::new(Vec::new());
    let (at, what) = (dir.join(name), describe(spec));
    if let Some(f) = FAILED.lock().unwrap_or_else(|e| e.into_inner()).iter().find(|f| f.0 == at && f.1 == what) {
        return Err(DemError::StoredBed { name: name.to_string(), message: f.2.clone() });
    }
    let made = prepared(dir, name, spec, progress);
    if let Err(e) = &made {
        FAILED.lock().unwrap_or_else(|e| e.into_inner()).push((at, what, e.to_string()));
    }
    made
}

fn prepared(dir: &Path, name: &str, spec: &BedSpec, progress: &mut Progress) -> Result<BedInfo, DemError> {
    let (ck, info_path) = (dir.join(format!("{name}.ck")), dir.join(format!("{name}.json")));
    if let Ok(text) = std::fs::read_to_string(&info_path) {
        if let Ok(info) = serde_json::from_str::<BedInfo>(&text) {
            if info.spec == describe(spec) && ck.exists() && info.phi_se.is_some() {
                tracing::debug!(bed = name, particles = info.particles, "prepared bed read from {}", ck.display());
                return Ok(info);
            }
        }
    }
    tracing::info!(bed = name, "preparing the bed: {}", describe(spec));
    let started = std::time::Instant::now();
    let mut last = 0.0;
    let b = bed::prepare(spec, &mut |t| {
        if t - last >= 0.05 {
            last = t;
            progress(&format!("preparing the {name} bed: {:.2} s simulated", t));
        }
    })
    .map_err(|e| DemError::StoredBed { name: name.to_string(), message: e.to_string() })?;
    checkpoint::save(&b.engine, &ck)?;
    let info = BedInfo {
        name: name.into(),
        spec: describe(spec),
        particles: b.engine.particles().len(),
        floor: spec.floor,
        phi: b.phi,
        phi_se: Some(b.phi_se),
        surface_z: b.surface_z,
        steps: b.steps,
        wall_s: started.elapsed().as_secs_f64(),
        checkpoint: ck,
    };
    write_bytes_atomic(&info_path, serde_json::to_string_pretty(&info).unwrap().as_bytes())?;
    Ok(info)
}
