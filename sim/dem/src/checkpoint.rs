//! Checkpoints: the whole engine state in one binary file, so a long run killed part way resumes
//! where its last checkpoint left it and gives the same bits as a run never stopped.
//!
//! The file holds every particle array (in the engine's current order), the forces of the last
//! evaluation (velocity Verlet's next half kick needs them), the positions the neighbour lists
//! were built at (so resuming rebuilds the same lists and sums each particle's contacts in the
//! same order), the contacts' tangential springs, the laws, the box, the intruders, the
//! simulated window and the cell order. All numbers are stored as their IEEE bits,
//! little-endian. It is written to a temporary name and renamed, so a kill mid-write leaves the
//! previous checkpoint in place, never half of one.

use super::cell_list::CellOrder;
use super::contact::{ContactLaw, Tangential};
use super::engine::{Engine, EngineSetup, Particles, Window};
use super::engine_parts::State;
use super::intruder::{Intruder, Motion};
use super::solid::{Section, Solid};
use crate::error::DemError;
use std::path::Path;

const MAGIC: &[u8; 8] = b"SSDEMCK6";
/// The version before the tangential law's choice (read, springs).
const MAGIC_5: &[u8; 8] = b"SSDEMCK5";
/// The version before the cell order (read, cells in layers).
const MAGIC_4: &[u8; 8] = b"SSDEMCK4";
/// The version before the simulated window (read, no window).
const MAGIC_3: &[u8; 8] = b"SSDEMCK3";
/// The version before the intruders' end-face force (read, its end-face forces zero, no window).
const MAGIC_2: &[u8; 8] = b"SSDEMCK2";

#[derive(Default)]
struct Out(Vec<u8>);

impl Out {
    fn f(&mut self, x: f64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn u(&mut self, x: u64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn v3s(&mut self, v: &[[f64; 3]]) {
        self.u(v.len() as u64);
        for x in v {
            x.iter().for_each(|&c| self.f(c));
        }
    }
    fn fs(&mut self, v: &[f64]) {
        self.u(v.len() as u64);
        v.iter().for_each(|&c| self.f(c));
    }
    fn s(&mut self, s: &str) {
        self.u(s.len() as u64);
        self.0.extend_from_slice(s.as_bytes());
    }
    fn law(&mut self, l: &ContactLaw) {
        [l.k, l.g_n, l.mu].iter().for_each(|&x| self.f(x));
        self.u(match l.tangential {
            Tangential::Spring => 0,
            Tangential::Coulomb => 1,
        });
    }
}

struct In<'a> {
    data: &'a [u8],
    at: usize,
    path: &'a Path,
}

impl<'a> In<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], DemError> {
        if self.at + n > self.data.len() {
            return Err(DemError::checkpoint(self.path, format!("checkpoint truncated at byte {} (expected {} more bytes)", self.at, n)));
        }
        let s = &self.data[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn f(&mut self) -> Result<f64, DemError> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn u(&mut self) -> Result<u64, DemError> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn len(&mut self) -> Result<usize, DemError> {
        let n = self.u()? as usize;
        if n > self.data.len() {
            return Err(DemError::checkpoint(self.path, format!("corrupt checkpoint (a count of {n} at byte {})", self.at - 8)));
        }
        Ok(n)
    }
    fn v3s(&mut self) -> Result<Vec<[f64; 3]>, DemError> {
        let n = self.len()?;
        (0..n).map(|_| Ok([self.f()?, self.f()?, self.f()?])).collect()
    }
    fn v3(&mut self) -> Result<[f64; 3], DemError> {
        Ok([self.f()?, self.f()?, self.f()?])
    }
    fn fs(&mut self) -> Result<Vec<f64>, DemError> {
        let n = self.len()?;
        (0..n).map(|_| self.f()).collect()
    }
    fn s(&mut self) -> Result<String, DemError> {
        let n = self.len()?;
        String::from_utf8(self.take(n)?.to_vec())
            .map_err(|_| DemError::checkpoint(self.path, "corrupt checkpoint (a name that is not UTF-8)"))
    }
    /// A law; `chosen` when the checkpoint records the tangential law (springs before).
    fn law(&mut self, chosen: bool) -> Result<ContactLaw, DemError> {
        let (k, g_n, mu) = (self.f()?, self.f()?, self.f()?);
        let tangential = match if chosen { self.u()? } else { 0 } {
            0 => Tangential::Spring,
            1 => Tangential::Coulomb,
            t => return Err(DemError::checkpoint(self.path, format!("corrupt checkpoint (tangential law {t}, expected 0 or 1)"))),
        };
        Ok(ContactLaw { k, g_n, mu, tangential })
    }
}

fn put_solid(o: &mut Out, s: &Solid) {
    match s {
        Solid::Sphere { radius } => {
            o.u(0);
            o.f(*radius);
        }
        Solid::Prism { section, half_length } => {
            o.u(1);
            o.f(*half_length);
            match section {
                Section::Rect { half } => {
                    o.u(0);
                    o.f(half[0]);
                    o.f(half[1]);
                }
                Section::Circle { radius } => {
                    o.u(1);
                    o.f(*radius);
                }
                Section::Polygon { vertices } => {
                    o.u(2);
                    o.u(vertices.len() as u64);
                    for v in vertices {
                        o.f(v[0]);
                        o.f(v[1]);
                    }
                }
            }
        }
    }
}

fn get_solid(i: &mut In) -> Result<Solid, DemError> {
    let bad = |what: &str, path: &Path| DemError::checkpoint(path, format!("corrupt checkpoint (unknown {what} kind)"));
    Ok(match i.u()? {
        0 => Solid::Sphere { radius: i.f()? },
        1 => {
            let half_length = i.f()?;
            let section = match i.u()? {
                0 => Section::Rect { half: [i.f()?, i.f()?] },
                1 => Section::Circle { radius: i.f()? },
                2 => {
                    let n = i.len()?;
                    Section::Polygon { vertices: (0..n).map(|_| Ok([i.f()?, i.f()?])).collect::<Result<_, DemError>>()? }
                }
                _ => return Err(bad("section", i.path)),
            };
            Solid::Prism { section, half_length }
        }
        _ => return Err(bad("solid", i.path)),
    })
}

/// The engine's state as checkpoint bytes.
pub fn encode(e: &Engine) -> Vec<u8> {
    let mut o = Out::default();
    o.0.extend_from_slice(MAGIC);
    let (params, state, built_at) = e.saved();
    let p = &state.particles;
    o.v3s(&p.pos);
    o.v3s(&p.vel);
    o.v3s(&p.omega);
    o.fs(&p.radius);
    o.fs(&p.mass);
    o.u(p.id.len() as u64);
    p.id.iter().for_each(|&i| o.u(i as u64));
    o.v3s(&state.force);
    o.v3s(&state.torque);
    o.v3s(built_at);
    o.v3s(&state.pair_springs);
    o.u(state.surface_springs.len() as u64);
    for (key, s) in &state.surface_springs {
        o.u(*key);
        s.iter().for_each(|&x| o.f(x));
    }
    o.law(&params.law);
    o.law(&params.wall_law);
    params.size.iter().for_each(|&x| o.f(x));
    o.f(params.gravity);
    o.f(params.dt);
    o.u(state.steps as u64);
    o.u(state.intruders.len() as u64);
    for b in &state.intruders {
        o.s(&b.name);
        put_solid(&mut o, &b.solid);
        for v in [b.pos, b.rot[0], b.rot[1], b.rot[2], b.vel, b.omega, b.force, b.torque, b.force_ends] {
            v.iter().for_each(|&x| o.f(x));
        }
        o.law(&b.law);
        match &b.motion {
            Motion::Prescribed => o.u(0),
            Motion::Free { mass, inertia, rotate } => {
                o.u(1);
                o.f(*mass);
                inertia.iter().for_each(|&x| o.f(x));
                o.u(*rotate as u64);
            }
        }
    }
    match e.window() {
        None => o.u(0),
        Some(w) => {
            o.u(if w.around.is_some() { 2 } else { 1 });
            w.lo.iter().chain(&w.hi).for_each(|&x| o.f(x));
            if let Some(around) = w.around {
                o.f(around);
            }
        }
    }
    o.u(match e.cell_order() {
        CellOrder::Layers => 0,
        CellOrder::Slabs => 1,
    });
    o.0
}

/// An engine from checkpoint bytes (`path` names the file in errors).
pub fn decode(data: &[u8], path: &Path) -> Result<Engine, DemError> {
    let v2 = data.len() >= 8 && &data[..8] == MAGIC_2;
    let v3 = data.len() >= 8 && &data[..8] == MAGIC_3;
    let v4 = data.len() >= 8 && &data[..8] == MAGIC_4;
    let v5 = data.len() >= 8 && &data[..8] == MAGIC_5;
    if data.len() < 8 || (&data[..8] != MAGIC && !v2 && !v3 && !v4 && !v5) {
        return Err(DemError::checkpoint(
            path,
            format!("not a sandswim DEM checkpoint (expected it to start with {:?})", std::str::from_utf8(MAGIC).unwrap()),
        ));
    }
    let mut i = In { data, at: 8, path };
    let (pos, vel, omega, radius, mass) = (i.v3s()?, i.v3s()?, i.v3s()?, i.fs()?, i.fs()?);
    let n = i.len()?;
    let id = (0..n).map(|_| Ok(i.u()? as u32)).collect::<Result<Vec<_>, DemError>>()?;
    let (force, torque, built_at, pair_springs) = (i.v3s()?, i.v3s()?, i.v3s()?, i.v3s()?);
    let n_surface = i.len()?;
    let surface_springs = (0..n_surface).map(|_| Ok((i.u()?, i.v3()?))).collect::<Result<Vec<_>, DemError>>()?;
    let count = pos.len();
    if [vel.len(), omega.len(), radius.len(), mass.len(), id.len(), force.len(), torque.len(), built_at.len()].iter().any(|&l| l != count) {
        return Err(DemError::checkpoint(path, "corrupt checkpoint (particle arrays of different lengths)"));
    }
    let chosen = !(v2 || v3 || v4 || v5);
    let (law, wall_law) = (i.law(chosen)?, i.law(chosen)?);
    let size = i.v3()?;
    let (gravity, dt, steps) = (i.f()?, i.f()?, i.u()? as usize);
    let bodies = i.len()?;
    let mut intruders = Vec::with_capacity(bodies);
    for _ in 0..bodies {
        let name = i.s()?;
        let solid = get_solid(&mut i)?;
        let (pos, r0, r1, r2, vel, omega, force, torque) = (i.v3()?, i.v3()?, i.v3()?, i.v3()?, i.v3()?, i.v3()?, i.v3()?, i.v3()?);
        let force_ends = if v2 { [0.0; 3] } else { i.v3()? };
        let law = i.law(chosen)?;
        let motion = match i.u()? {
            0 => Motion::Prescribed,
            1 => Motion::Free { mass: i.f()?, inertia: i.v3()?, rotate: i.u()? != 0 },
            _ => return Err(DemError::checkpoint(path, "corrupt checkpoint (unknown motion kind)")),
        };
        intruders.push(Intruder { name, solid, pos, rot: [r0, r1, r2], vel, omega, motion, law, force, torque, force_ends });
    }
    let window = if v2 || v3 {
        None
    } else {
        match i.u()? {
            0 => None,
            1 => Some(Window::boxed(i.v3()?, i.v3()?)),
            2 => Some(Window { lo: i.v3()?, hi: i.v3()?, around: Some(i.f()?) }),
            _ => return Err(DemError::checkpoint(path, "corrupt checkpoint (unknown window flag)")),
        }
    };
    let order = if v2 || v3 || v4 {
        CellOrder::Layers
    } else {
        match i.u()? {
            0 => CellOrder::Layers,
            1 => CellOrder::Slabs,
            _ => return Err(DemError::checkpoint(path, "corrupt checkpoint (unknown cell order)")),
        }
    };
    if i.at != data.len() {
        return Err(DemError::checkpoint(path, format!("corrupt checkpoint ({} bytes after the end)", data.len() - i.at)));
    }
    let particles = Particles { pos, vel, omega, radius, mass, id };
    let state = State { particles, intruders, steps, force, torque, pair_springs, surface_springs };
    let setup = EngineSetup { law, wall_law, size, gravity, dt };
    let mut e = Engine::resumed(setup, order, state, &built_at)
        .map_err(|what| DemError::checkpoint(path, format!("corrupt checkpoint ({what})")))?;
    e.set_window(window);
    Ok(e)
}

/// Writes a checkpoint atomically (a temporary file in the same folder, then renamed).
pub fn save(e: &Engine, path: &Path) -> Result<(), DemError> {
    Ok(sandswim_core::atomic_file::write_bytes_atomic(path, &encode(e))?)
}

pub fn load(path: &Path) -> Result<Engine, DemError> {
    let data = std::fs::read(path).map_err(|err| DemError::io(path, err))?;
    decode(&data, path)
}

/// Runs `engine` until `steps` steps in all, checkpointing to `path` every `every` steps (and at
/// the end); `each` sees the engine after every step (records, progress) and may stop the run by
/// returning false — as a kill would, after the last checkpoint.
pub fn run(engine: &mut Engine, steps: usize, every: usize, path: &Path, mut each: impl FnMut(&Engine) -> bool) -> Result<bool, DemError> {
    while engine.steps() < steps {
        engine.step();
        if !each(engine) {
            return Ok(false);
        }
        if engine.steps().is_multiple_of(every.max(1)) || engine.steps() == steps {
            save(engine, path)?;
        }
    }
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::lattice_bed;
    use crate::media::Medium;
    use crate::vec3;

    fn engine() -> Engine {
        let m = Medium::glass_3mm();
        let p = lattice_bed([0.0016, 0.0016, 0.0016], [0.0184, 0.0184, 0.02], 0.00305, 0.003, 2470.0);
        let mut e = Engine::new(p, EngineSetup::one_law(m.particle_particle, [0.02, 0.02, 0.03], 1e-5));
        let mut ball = Intruder::new(
            "ball",
            Solid::Sphere { radius: 0.004 },
            [0.01, 0.01, 0.026],
            vec3::IDENTITY,
            m.particle_body,
            Motion::Free { mass: 0.002, inertia: [1e-8; 3], rotate: true },
        );
        ball.vel = [0.0, 0.0, -0.5];
        e.add_intruder(ball);
        // Only the grains at x < 15 mm simulated, the arrays in slabs across x: the window and
        // the cell order are part of the state.
        e.set_cell_order(CellOrder::Slabs);
        e.set_window(Some(Window::boxed([-1.0; 3], [0.015, 1.0, 1.0])));
        e
    }

    /// A run stopped after a checkpoint and resumed from the file ends with the same bits as
    /// one that never stopped.
    #[test]
    fn resume_after_a_kill_gives_identical_results() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bed.ck");
        let mut whole = engine();
        for _ in 0..1500 {
            whole.step();
        }
        let mut killed = engine();
        // Checkpoints every 400 steps; "killed" at step 1000, so the file holds step 800.
        let finished = run(&mut killed, 1500, 400, &path, |e| e.steps() < 1000).unwrap();
        assert!(!finished);
        let mut resumed = load(&path).unwrap();
        assert_eq!(resumed.steps(), 800);
        assert!(run(&mut resumed, 1500, 400, &path, |_| true).unwrap());
        assert_eq!(resumed.particles(), whole.particles());
        assert_eq!(resumed.intruders(), whole.intruders());
        // The ball has met the grains: it is no longer in free fall.
        let free_fall = -0.5 - 9.81 * whole.time();
        assert!((resumed.intruders()[0].vel[2] - free_fall).abs() > 0.05, "{:?}", resumed.intruders()[0].vel);
    }

    /// The tangential law is part of the state: Coulomb's comes back as Coulomb's, and a run
    /// with it differs from one with the springs (the law is used, not only stored).
    #[test]
    fn the_tangential_law_is_kept_and_used() {
        let coulomb = |l: ContactLaw| ContactLaw { tangential: Tangential::Coulomb, ..l };
        let mut e = engine();
        e.set_law(coulomb(*e.law()));
        e.set_wall_law(coulomb(*e.wall_law()));
        e.intruders_mut()[0].law = coulomb(e.intruders()[0].law);
        let back = decode(&encode(&e), Path::new("c.ck")).unwrap();
        assert_eq!((back.law(), back.wall_law(), back.intruders()[0].law), (e.law(), e.wall_law(), e.intruders()[0].law));
        let mut springs = engine();
        for _ in 0..1500 {
            e.step();
            springs.step();
        }
        assert_ne!(e.particles().vel, springs.particles().vel);
    }

    /// A window around the bodies comes back as it was, holds the same grains, and the run
    /// goes on with the same bits.
    #[test]
    fn a_window_around_the_bodies_is_kept() {
        let mut e = engine();
        e.set_window(Some(Window { lo: [-1.0; 3], hi: [1.0; 3], around: Some(0.01) }));
        let back = decode(&encode(&e), Path::new("c.ck")).unwrap();
        assert_eq!(back.window(), e.window());
        assert!(e.frozen_count() > 10 && e.frozen_count() < e.particles().len() - 10, "{} held", e.frozen_count());
        assert_eq!(back.frozen_count(), e.frozen_count());
        let (mut a, mut b) = (e, back);
        for _ in 0..300 {
            a.step();
            b.step();
        }
        assert_eq!(a.particles(), b.particles());
    }

    #[test]
    fn damaged_files_are_refused_with_their_name() {
        let bytes = encode(&engine());
        let p = Path::new("run/bed.ck");
        let err = decode(&bytes[..bytes.len() / 2], p).err().unwrap().to_string();
        assert!(err.contains("run/bed.ck") && err.contains("truncated"), "{err}");
        let err = decode(b"not a checkpoint", p).err().unwrap().to_string();
        assert!(err.contains("not a sandswim DEM checkpoint"), "{err}");
    }
}
