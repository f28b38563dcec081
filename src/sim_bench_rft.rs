//! `sandswim sim bench-rft`: the cost of the RFT tier — one cycle of the sandfish (N segments,
//! A/λ = 0.2, one period on the body, 2 Hz) in a medium's force law, solved and integrated as a
//! scene's swim is (`instants_per_cycle` instants, or `--instants`), repeated and timed. The last line is
//! `ms_per_cycle=<number>`.

use sandswim_sim::gait::Gait;
use sandswim_sim::rft::force_law::ForceLaw;
use sandswim_sim::rft::swimmer::{instants_per_cycle, swim, RftOptions};
use std::path::Path;

pub fn bench_rft(segments: usize, instants: Option<usize>, repeats: usize, law_path: &Path, quiet: bool) -> anyhow::Result<()> {
    anyhow::ensure!(segments >= 2, "--segments must be at least 2");
    anyhow::ensure!(repeats >= 1, "--repeats must be at least 1");
    let scenes_use = instants_per_cycle(segments);
    let instants = instants.unwrap_or(scenes_use);
    anyhow::ensure!(instants >= 8, "--instants must be at least 8");
    let text = std::fs::read_to_string(law_path)
        .map_err(|e| anyhow::anyhow!("{}: {e} (a force law from `sandswim sim calibrate-rft`)", law_path.display()))?;
    let law = ForceLaw::from_toml(&text, &law_path.display().to_string()).map_err(anyhow::Error::msg)?;
    let body = sandswim_sim::body::sandfish(segments);
    let gait = Gait::TravelingWave { amplitude_to_wavelength: 0.2, periods_on_body: 1.0, frequency_hz: 2.0 };
    // One untimed run (caches, page faults), then the timed ones.
    let first = swim(&body, &gait, &law, RftOptions::default(), 1, instants).map_err(anyhow::Error::msg)?;
    let started = std::time::Instant::now();
    let mut eta = 0.0;
    for _ in 0..repeats {
        eta = swim(&body, &gait, &law, RftOptions::default(), 1, instants).map_err(anyhow::Error::msg)?.wave_efficiency;
    }
    let ms = 1e3 * started.elapsed().as_secs_f64() / repeats as f64;
    anyhow::ensure!(eta == first.wave_efficiency, "the swim is not repeatable ({eta} then {})", first.wave_efficiency);
    if !quiet {
        println!(
            "RFT bench: sandfish of {segments} segments, A/λ = 0.2, ξ = 1, f = 2 Hz, law {} ({}), the balance solved at {instants} \
            instants per cycle (scenes: {scenes_use}), {repeats} repeats, 1 thread",
            law_path.display(),
            law.medium
        );
        println!(
            "η = {:.4}, {:.4} bl/cycle, worst force residual {:.1e} N of {:.2} N, {} instants solved (the rest mirrored), {:.1} \
            balance evaluations per solve",
            first.wave_efficiency,
            first.bl_per_cycle,
            first.worst_residual,
            first.force_scale,
            first.solved_instants,
            first.evaluations as f64 / first.solved_instants as f64
        );
    }
    println!("ms_per_cycle={ms:.4}");
    Ok(())
}
