//! Every shipped scene (`scenes/*.toml`) parses, with its sweep expanded; an RFT scene finds its
//! medium's calibrated force law (`media/rft-*.toml`) or, while none is shipped, says which file
//! it misses and the command that makes it.

use sandswim_sim::scene::Tier;
use sandswim_sim::Scene;
use std::path::Path;

#[test]
fn every_shipped_scene_loads() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap().flatten() {
        let path = entry.path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let scenes = match Scene::load(&path) {
            Ok(s) => s,
            Err(e) if name.ends_with("-rft") => {
                let e = e.to_string();
                assert!(e.contains("media") && e.contains("rft-") && e.contains("sandswim sim calibrate-rft"), "{name}: {e}");
                seen += 1;
                continue;
            }
            Err(e) => panic!("{}: {e}", path.display()),
        };
        assert!(!scenes.is_empty());
        for s in &scenes {
            let tier = if name.ends_with("-rft") {
                Tier::Rft
            } else if name.ends_with("-dem") {
                Tier::Dem
            } else {
                Tier::Kinematic
            };
            assert_eq!(s.tier, tier, "{name}");
            if tier == Tier::Rft {
                let law = s.medium.rft_law.as_ref().unwrap();
                assert_eq!(law.medium, s.medium.name, "{name}: the law is for another medium");
                // A lone element's drags (`calibrate-rft`) or a DEM swim's own (`swim-law`).
                assert!(
                    law.source.contains("calibrate-rft") || law.source.contains("swim-law"),
                    "{name}: the law's source is {:?}",
                    law.source
                );
            }
        }
        if name.starts_with("sweep-") {
            assert!(scenes.len() >= 3, "{name}: a sweep of {} points", scenes.len());
        }
        seen += 1;
    }
    assert!(seen >= 16, "{seen} scenes");
}

/// Which shipped DEM scenes bend the body tighter than its width allows ([`sandswim_sim::bend`]):
/// the amplitude sweep's points from A/λ 0.3 (radius over half-width 0.81; 1.06 at 0.25) and
/// the periods sweep's ξ 1.6 (0.92) — runs that crush grains in the fold — and none of the single
/// scenes, the frequency, friction, segment or robot sweeps.
#[test]
fn only_the_upper_amplitude_and_periods_sweeps_fold_the_body() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut folded = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap().flatten() {
        let path = entry.path();
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        if !name.ends_with("-dem") {
            continue;
        }
        for s in Scene::load(&path).unwrap() {
            let bend = sandswim_sim::bend::tightest_bend(&s.body, &s.gait, 64);
            if bend.folds() {
                folded.push(format!("{name} {}", s.label));
            }
        }
    }
    folded.sort();
    assert_eq!(
        folded,
        [
            "sweep-amplitude-dem al0.3",
            "sweep-amplitude-dem al0.35",
            "sweep-amplitude-dem al0.4",
            "sweep-amplitude-dem al0.5",
            "sweep-periods-dem xi1.6"
        ]
    );
}
