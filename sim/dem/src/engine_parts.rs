//! The engine's data, in the four kinds a step touches: what it is run with (`Params`), what
//! it advances and a checkpoint saves (`State`), what it rebuilds from the state
//! (`Workspace`: lists, caches and per-pass scratch, all in the grains' current order), and
//! what it only counts (`Counters`). [`EngineSetup`] names what a caller sets to build an engine.

use super::block_forces::PeakOverlap;
use super::cell_list::CellGrid;
use super::contact::ContactLaw;
use super::intruder::Intruder;
use super::neighbour_list::NeighbourList;
use super::particles::Particles;
use super::vec3::V3;
use super::window::Window;

/// Standard gravity (m/s²).
pub const STANDARD_GRAVITY: f64 = 9.81;

/// What an engine is built with, each named where it is built:
/// `Engine::new(grains, EngineSetup { law, wall_law, size, gravity, dt })`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EngineSetup {
    /// The grain–grain contact law.
    pub law: ContactLaw,
    /// The grain–wall contact law (floor and side walls).
    pub wall_law: ContactLaw,
    /// The box [0, size] (m), open at the top.
    pub size: [f64; 3],
    /// Gravity (m/s², downwards).
    pub gravity: f64,
    /// The time step (s).
    pub dt: f64,
}

impl EngineSetup {
    /// One law for grains and walls, under standard gravity.
    pub fn one_law(law: ContactLaw, size: [f64; 3], dt: f64) -> EngineSetup {
        EngineSetup { law, wall_law: law, size, gravity: STANDARD_GRAVITY, dt }
    }
}

/// What a step is run with: set by the caller, never changed by a step.
#[derive(Clone, Debug)]
pub(crate) struct Params {
    pub(crate) law: ContactLaw,
    pub(crate) wall_law: ContactLaw,
    pub(crate) size: [f64; 3],
    pub(crate) gravity: f64,
    pub(crate) dt: f64,
    /// Drag on every grain, −m·air_drag·v (1/s): the air of a fluidised bed while it is prepared
    /// (0 otherwise).
    pub(crate) air_drag: f64,
    /// The region simulated, when not the whole box ([`super::engine::Engine::set_window`]).
    pub(crate) window: Option<Window>,
    /// Whether idle blocks are skipped (the tests compare against not skipping them).
    pub(crate) skip_idle: bool,
}

impl Params {
    pub(crate) fn new(setup: EngineSetup) -> Params {
        let EngineSetup { law, wall_law, size, gravity, dt } = setup;
        Params { law, wall_law, size, gravity, dt, air_drag: 0.0, window: None, skip_idle: true }
    }
}

/// What a step advances, and all a checkpoint needs to go on with the same bits (with the
/// positions the lists were built at).
#[derive(Clone, Debug, Default)]
pub(crate) struct State {
    pub(crate) particles: Particles,
    pub(crate) intruders: Vec<Intruder>,
    /// Steps since the clock was started.
    pub(crate) steps: usize,
    /// Each grain's force and torque at the current positions (the next half kick's).
    pub(crate) force: Vec<V3>,
    pub(crate) torque: Vec<V3>,
    /// Tangential springs (m): one per neighbour-list entry (zero when apart), and one per grain
    /// touching a wall or intruder, sorted by [`super::spring_history::surface_key`].
    pub(crate) pair_springs: Vec<V3>,
    pub(crate) surface_springs: Vec<(u64, V3)>,
}

impl State {
    pub(crate) fn new(particles: Particles) -> State {
        let n = particles.len();
        State { particles, force: vec![[0.0; 3]; n], torque: vec![[0.0; 3]; n], ..State::default() }
    }
}

/// What the engine derives from the state and keeps between steps to save work, in the grains'
/// current order: rebuilt, never read, by anything outside the engine.
pub(crate) struct Workspace {
    pub(crate) grid: CellGrid,
    pub(crate) neighbours: NeighbourList,
    /// The shares (force, torque) of the pairs whose second particle is in a later block.
    pub(crate) slots: Vec<(V3, V3)>,
    /// Which grains lie outside the window (held fixed), empty when there is no window.
    pub(crate) frozen: Vec<bool>,
    /// Per block of [`super::neighbour_list::BLOCK`] grains, whether any of them is simulated or
    /// within contact reach of one (empty when every block is): the others are skipped outright.
    pub(crate) busy: Vec<bool>,
    /// Each grain's half-kick factors (0.5 dt / m, 0.5 dt / I), and the (dt's bits, grains,
    /// reorderings) they were computed for.
    pub(crate) kicks: Vec<[f64; 2]>,
    pub(crate) kicks_for: (u64, usize, u64),
    /// Each block's time in the last force pass (ns), to cut the next pass's segments evenly
    /// (timing only: the bits do not depend on the cut).
    pub(crate) block_cost: Vec<f64>,
}

impl Workspace {
    /// An empty workspace for grains of largest radius `r_max` in a box of `size`: cells one
    /// diameter and the skin wide, the box's height doubled so a splashing grain stays binned.
    pub(crate) fn new(size: [f64; 3], r_max: f64, skin_diameters: f64) -> Workspace {
        let skin = skin_diameters * 2.0 * r_max;
        Workspace {
            grid: CellGrid::new([0.0; 3], [size[0], size[1], 2.0 * size[2]], 2.0 * r_max + skin),
            neighbours: NeighbourList::new(skin),
            slots: Vec::new(),
            frozen: Vec::new(),
            busy: Vec::new(),
            kicks: Vec::new(),
            kicks_for: (0, usize::MAX, 0),
            block_cost: Vec::new(),
        }
    }
}

/// What the engine counts and measures: read by callers, never by a step's arithmetic.
#[derive(Clone, Debug, Default)]
pub(crate) struct Counters {
    /// Wall time spent in each stage so far.
    pub(crate) times: StepTimes,
    /// Reorderings of the arrays so far (the kick factors follow them).
    pub(crate) reorders: u64,
    /// The deepest overlap of a grain with an intruder since it was last taken, as a fraction of
    /// the grain's radius (a diagnostic).
    pub(crate) peak_intruder_overlap: PeakOverlap,
}

/// Wall time (s) an engine has spent in each stage of its steps: neighbour search (staleness
/// checks, reordering, list builds), forces, and the integration's kicks and drift.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepTimes {
    pub neighbours_s: f64,
    pub forces_s: f64,
    pub integrate_s: f64,
}

impl std::ops::Sub for StepTimes {
    type Output = StepTimes;
    fn sub(self, before: StepTimes) -> StepTimes {
        StepTimes {
            neighbours_s: self.neighbours_s - before.neighbours_s,
            forces_s: self.forces_s - before.forces_s,
            integrate_s: self.integrate_s - before.integrate_s,
        }
    }
}
