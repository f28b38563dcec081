//! `sandswim sim validate [--quick] [--only 3,6] --out DIR`: the DEM validation suite (tests 1–6 of the
//! `sandswim_experiments::validation` module), each test's tables as CSV, its figures as SVG, and
//! `validation.md` (criteria, tables, figures, cost) in DIR. Beds and finished trials stay in
//! DIR (`beds/`, `trials/`, with MCAP records), so a killed or repeated run resumes. Exits 1
//! when a test fails; the last line is a one-line summary. The beds are made side by side
//! first, then the tests run side by side, and so do the drags and drops within a test (each
//! engine's loops on the pool's threads as they come free; the results do not depend on it).

use rayon::prelude::*;
use sandswim_experiments::validation::{collision, packing, rod_drag, sphere_impact, time_step, wedge_drag, Options, Outcome, Progress};
use std::fmt::Write as _;
use std::path::Path;

pub fn validate(quick: bool, only: &[usize], seed: u64, out: &Path, quiet: bool) -> anyhow::Result<i32> {
    if let Some(bad) = only.iter().find(|&&n| !(1..=6).contains(&n)) {
        anyhow::bail!("--only {bad}: the suite's tests are numbered 1 to 6");
    }
    std::fs::create_dir_all(out).map_err(|e| anyhow::anyhow!("{}: {e}", out.display()))?;
    let opts = Options { quick, dir: out.to_path_buf(), stop_after: None, seed };
    let started = std::time::Instant::now();
    let bar = indicatif::ProgressBar::new_spinner();
    if quiet {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    let say = |m: &str| bar.set_message(m.to_owned());
    type Test = fn(&Options, &mut Progress) -> Result<Outcome, sandswim_experiments::ExperimentError>;
    let tests: [(usize, &str, Test); 6] = [
        (1, "binary collision", |o, _| Ok(collision::run(o))),
        (2, "packing fractions", packing::run),
        (3, "rod drag", rod_drag::run),
        (4, "wedge drag", wedge_drag::run),
        (5, "sphere impact", sphere_impact::run),
        (6, "time-step convergence", time_step::run),
    ];
    let chosen: Vec<usize> = (1..=6).filter(|n| only.is_empty() || only.contains(n)).collect();
    // The beds first, side by side (a bed that fails is reported by the tests that stand in it).
    let beds = packing::beds_of_tests(&opts, &chosen);
    let t0 = std::time::Instant::now();
    let prepared: Vec<bool> = beds.par_iter().map(|b| packing::bed(&opts, b, &mut { say }).is_ok()).collect();
    if !beds.is_empty() {
        let secs = t0.elapsed().as_secs_f64();
        bar.suspend(|| {
            println!(
                "beds: {} of {} ready ({}) ({secs:.0} s)",
                prepared.iter().filter(|&&ok| ok).count(),
                beds.len(),
                beds.iter().map(|b| b.0.as_str()).collect::<Vec<_>>().join(", ")
            )
        });
    }
    let beds_s = t0.elapsed().as_secs_f64();
    // Then the tests side by side, each on the pool's threads as they come free; 6 after 3, whose
    // 5 cm/s drag at the default step it reads back (no two tasks make one trial at once: a
    // waiting thread of the pool may take up another test, so a lock could be waited on by its
    // own holder).
    let chains: Vec<Vec<usize>> = [vec![1], vec![2], vec![3, 6], vec![4], vec![5]]
        .into_iter()
        .map(|c| c.into_iter().filter(|n| chosen.contains(n)).collect::<Vec<_>>())
        .filter(|c| !c.is_empty())
        .collect();
    let run_test = |number: usize| -> anyhow::Result<(Outcome, f64)> {
        let (_, name, test) = tests[number - 1];
        let t0 = std::time::Instant::now();
        let outcome = match test(&opts, &mut { say }) {
            Ok(o) => o,
            Err(e) => {
                let mut o = Outcome { number, name: name.into(), ..Default::default() };
                o.check(false, format!("could not run: {e}"));
                o
            }
        };
        let secs = t0.elapsed().as_secs_f64();
        bar.suspend(|| {
            println!("test {number} {name}: {} ({secs:.0} s)", if outcome.passed() { "passed" } else { "FAILED" });
            for (what, ok) in &outcome.criteria {
                println!("  {} {what}", if *ok { "ok  " } else { "FAIL" });
            }
        });
        write_outputs(&outcome, out)?;
        Ok((outcome, secs))
    };
    let mut outcomes = Vec::new();
    for chain in
        chains.par_iter().map(|c| c.iter().map(|&n| run_test(n)).collect::<anyhow::Result<Vec<_>>>()).collect::<anyhow::Result<Vec<_>>>()?
    {
        outcomes.extend(chain);
    }
    bar.finish_and_clear();
    outcomes.sort_by_key(|o| o.0.number);
    write_report(&outcomes, beds_s, quick, out)?;
    let passed = outcomes.iter().filter(|o| o.0.passed()).count();
    let failed: Vec<String> = outcomes.iter().filter(|o| !o.0.passed()).map(|o| o.0.number.to_string()).collect();
    let secs = started.elapsed().as_secs_f64();
    let mode = if quick { "quick" } else { "full" };
    if failed.is_empty() {
        println!(
            "validate ({mode}): {passed} of {} tests passed in {secs:.0} s; report in {}",
            outcomes.len(),
            out.join("validation.md").display()
        );
        Ok(0)
    } else {
        println!(
            "validate ({mode}): FAILED — {passed} of {} tests passed, failed: {} ({secs:.0} s); report in {}",
            outcomes.len(),
            failed.join(", "),
            out.join("validation.md").display()
        );
        Ok(1)
    }
}

fn write_outputs(o: &Outcome, out: &Path) -> anyhow::Result<()> {
    for t in &o.tables {
        let mut text = t.columns.join(",") + "\n";
        for r in &t.rows {
            text.push_str(&r.join(","));
            text.push('\n');
        }
        sandswim_core::atomic_file::write_bytes_atomic(&out.join(format!("{}.csv", t.name)), text.as_bytes())?;
    }
    for f in &o.figures {
        let series: Vec<(String, Vec<(f64, f64)>)> = f.series.iter().map(|s| (s.label.clone(), s.points.clone())).collect();
        let svg = sandswim_reports::charts::lines::lines_svg(&f.title, &f.x_label, &f.y_label, &series).map_err(anyhow::Error::msg)?;
        sandswim_core::atomic_file::write_bytes_atomic(&out.join(format!("{}.svg", f.name)), svg.as_bytes())?;
    }
    Ok(())
}

fn write_report(outcomes: &[(Outcome, f64)], beds_s: f64, quick: bool, out: &Path) -> anyhow::Result<()> {
    let mut md = String::new();
    let cmd = if quick { "sandswim sim validate --quick --out DIR" } else { "sandswim sim validate --out DIR" };
    let _ = writeln!(
        md,
        "# DEM validation ({})\n\nMade by `{cmd}` on {} thread(s).\n",
        if quick { "quick" } else { "full" },
        rayon::current_num_threads()
    );
    let _ = writeln!(
        md,
        "The beds were made first, side by side ({beds_s:.0} s), then the tests ran side by side, so their wall times \
        overlap (test 2 only measures its beds: their own walls are in its table).\n"
    );
    let _ = writeln!(md, "| test | result | largest bed (grains) | steps | wall time (s) |\n|---|---|---|---|---|");
    for (o, secs) in outcomes {
        let _ = writeln!(
            md,
            "| {} {} | {} | {} | {} | {secs:.0} |",
            o.number,
            o.name,
            if o.passed() { "passed" } else { "**failed**" },
            o.particles,
            o.steps
        );
    }
    for (o, _) in outcomes {
        let _ = writeln!(md, "\n## {} {}\n", o.number, o.name);
        for (what, ok) in &o.criteria {
            let _ = writeln!(md, "- {} {what}", if *ok { "✓" } else { "✗" });
        }
        for t in &o.tables {
            let _ = writeln!(
                md,
                "\n`{}.csv`:\n\n| {} |\n|{}|",
                t.name,
                t.columns.join(" | "),
                t.columns.iter().map(|_| "---").collect::<Vec<_>>().join("|")
            );
            for r in &t.rows {
                let _ = writeln!(md, "| {} |", r.join(" | "));
            }
        }
        for f in &o.figures {
            let _ = writeln!(md, "\n![{}]({}.svg)", f.title, f.name);
        }
    }
    sandswim_core::atomic_file::write_bytes_atomic(&out.join("validation.md"), md.as_bytes())?;
    Ok(())
}
