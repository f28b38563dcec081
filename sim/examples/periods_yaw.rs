//! The RFT sandfish over ξ (thesis Fig. 44's question): how far each wave turns the body, and
//! whether measuring the speed along the wave's axis rather than along the travel would make
//! the distance per cycle peak near ξ = 1. For each ξ: η and bl/cycle along the travel, the
//! travel's angle to the body's mean axis at t = 0, the shape frame's yaw swing over a cycle,
//! and bl/cycle along that axis.
//!
//! `cargo run --release -p sandswim-sim --example periods_yaw [A/λ]` (from the repository's root)

use sandswim_sim::dem_tier::swimmer::predicted_travel_turn;
use sandswim_sim::gait::Gait;
use sandswim_sim::rft::force_law::ForceLaw;
use sandswim_sim::rft::swimmer::{instants_per_cycle, swim, RftOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = "media/rft-glass-3mm.toml";
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e} (run from the repository's root)"))?;
    let law = ForceLaw::from_toml(&text, path)?;
    let body = sandswim_sim::body::sandfish(50);
    let amplitude_to_wavelength = match std::env::args().nth(1) {
        Some(a) => a.parse::<f64>().map_err(|e| format!("A/λ {a:?}: {e}"))?,
        None => 0.2,
    };
    println!("| ξ | η | bl/cycle | travel off the mean axis (°) | yaw swing (± °) | bl/cycle along the axis |");
    println!("|---|---|---|---|---|---|");
    for xi in [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.4, 1.6] {
        let gait = Gait::TravelingWave { amplitude_to_wavelength, periods_on_body: xi, frequency_hz: 2.0 };
        let s = swim(&body, &gait, &law, RftOptions::default(), 1, instants_per_cycle(body.segments()))?;
        let turn = predicted_travel_turn(&body, &gait, &law, RftOptions::default())?;
        let (lo, hi) = s.frame_path.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| (lo.min(p[3]), hi.max(p[3])));
        println!(
            "| {xi:.1} | {:.3} | {:.3} | {:.1} | {:.1} | {:.3} |",
            s.wave_efficiency,
            s.bl_per_cycle,
            turn.to_degrees(),
            0.5 * (hi - lo).to_degrees(),
            s.bl_per_cycle * turn.cos()
        );
    }
    Ok(())
}
