use sandswim_sim::dem::bed::*;
use sandswim_sim::dem::media::Medium;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mu: f64 = args[1].parse().unwrap();
    let taps: usize = args[2].parse().unwrap();
    let size: f64 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(0.04);
    let m = Medium::glass_3mm();
    let mut spec = BedSpec::new(m, [size, size], size, Packing::Loose, 1e-5, 1);
    spec.settle_mu = mu;
    spec.taps = taps;
    if let Some(a) = args.get(4) { spec.air_speed = a.parse().unwrap(); }
    let t = std::time::Instant::now();
    let bed = prepare(&spec, &mut |_| {}).unwrap();
    println!("mu {mu} taps {taps}: n {} phi {:.4} surface {:.1} mm steps {} in {:.1}s", bed.engine.particles.len(), bed.phi, bed.surface_z * 1e3, bed.steps, t.elapsed().as_secs_f64());
}
