//! `sandswim sim bench`: the DEM engine on the benchmark bed of `bench/liggghts-bed.in`
//! (3.0 mm glass spheres on the 3.05 mm simple cubic lattice in a 150×100×80 mm box, filled from
//! the floor; 29,184 spheres up to z = 60 mm), gravity, dt = 1e-5 s: settles S steps, then times
//! S steps. The last line is `particle_steps_per_s=<number>`.

use sandswim_dem::engine::{lattice_bed, Engine, EngineSetup};
use sandswim_dem::media::Medium;

pub fn bench(particles: usize, steps: usize, quiet: bool) -> anyhow::Result<()> {
    let medium = Medium::glass_3mm();
    let (spacing, size) = (0.00305, [0.15, 0.10, 0.08]);
    // The lattice points inside the fill region, bottom layers first, as many as asked.
    let mut bed =
        lattice_bed([0.0016, 0.0016, 0.0016], [0.1484, 0.0984, size[2] - 0.0016], spacing, medium.diameter_m, medium.density_kg_m3);
    anyhow::ensure!(
        particles >= 1 && particles <= bed.len(),
        "--particles must be between 1 and {} (the lattice in the 150×100×80 mm box)",
        bed.len()
    );
    bed.truncate(particles);
    let dt = 1e-5;
    let law = medium.particle_particle;
    if let Some(w) = medium.dt_warning(dt) {
        eprintln!("{w}");
    }
    let mut engine = Engine::new(bed, EngineSetup::one_law(law, size, dt));
    let threads = rayon::current_num_threads();
    if !quiet {
        println!(
            "DEM bench: {particles} spheres of {} (eq. 2: k = {:e}, G_n = {}, μ = {}), dt = {dt:e} s, {threads} thread{}",
            medium.name,
            law.k,
            law.g_n,
            law.mu,
            if threads == 1 { "" } else { "s" }
        );
    }
    let settle = std::time::Instant::now();
    engine.run(steps);
    let settle_s = settle.elapsed().as_secs_f64();
    let builds_before = engine.neighbour_builds();
    let split_before = engine.times();
    let timed = std::time::Instant::now();
    engine.run(steps);
    let secs = timed.elapsed().as_secs_f64();
    let builds = engine.neighbour_builds() - builds_before;
    let split = engine.times() - split_before;
    let rate = particles as f64 * steps as f64 / secs;
    if !quiet {
        let top = engine.particles().pos.iter().map(|p| p[2]).fold(0.0, f64::max);
        println!(
            "settled {steps} steps in {settle_s:.2} s; timed {steps} steps in {secs:.2} s; bed top {:.1} mm, kinetic energy {:.3e} J",
            top * 1e3,
            engine.kinetic_energy()
        );
        println!("neighbour lists built {builds} times in the timed steps (skin {} diameters)", sandswim_dem::engine::SKIN);
        let (listed, touching) = engine.listed_and_touching_pairs();
        println!(
            "pairs per grain at the end: {:.2} listed, {:.2} touching",
            listed as f64 / particles as f64,
            touching as f64 / particles as f64
        );
        let pct = |t: f64| 100.0 * t / secs;
        // In a run of steps the kicks and drift share the forces' passes (`Engine::run`): only
        // the bodies' motion and the first step's opening are timed as integration.
        println!(
            "time split: neighbour search {:.1} %, contact forces with the grains' kicks and drift {:.1} %, other integration {:.1} %",
            pct(split.neighbours_s),
            pct(split.forces_s),
            pct(split.integrate_s)
        );
        println!(
            "state digest {:016x} (the same bits on any thread count; any change of the arithmetic changes it)",
            engine.particles().digest()
        );
        println!(
            "memory: {:.0} bytes per particle (position, velocity, spin, radius, mass, force, torque, kick factors, and the neighbour \
            lists)",
            engine.bytes_per_particle()
        );
    }
    println!("particle_steps_per_s={rate:.0}");
    Ok(())
}
