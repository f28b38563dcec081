//! `sandswim sim bench`: runs the DEM engine on (part of) the LIGGGHTS benchmark bed and ends
//! with its figure; a bed larger than the box is refused with the limit.

use assert_cmd::Command;

#[test]
fn sim_bench_prints_particle_steps_last() {
    let out = Command::cargo_bin("sandswim").unwrap().args(["--threads", "1", "sim", "bench", "--particles", "600", "--steps", "20"]).assert().success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    let last = text.lines().last().unwrap_or("");
    let rate: f64 = last.strip_prefix("particle_steps_per_s=").unwrap_or_else(|| panic!("last line: {last}")).parse().unwrap();
    assert!(rate > 0.0);
    let err = Command::cargo_bin("sandswim").unwrap().args(["sim", "bench", "--particles", "10000000", "--steps", "1"]).assert().failure();
    let msg = String::from_utf8_lossy(&err.get_output().stderr).into_owned();
    assert!(msg.contains("--particles must be between 1 and"), "{msg}");
}
