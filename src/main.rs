//! sandswim: measure and simulate undulatory swimming in sand. The binary is the CLI only:
//! argument parsing, progress bars and the wiring between the library crates.

// The arguments' doc comments are their `--help` text, read in a terminal: `OUT/<run>` there
// is a path pattern, not an HTML tag.
#![allow(rustdoc::invalid_html_tags)]

mod bench;
mod bench_fitting;
mod bench_process;
mod bench_side_view;
mod cli_values;
mod compare;
mod demo;
mod file_search;
mod fit;
mod fit_points;
mod groups;
mod logging;
mod predict;
mod process;
mod progress;
mod reproduce;
mod reproduction_csv;
mod side_view;
mod sim_bench;
mod sim_bench_rft;
mod sim_calibrate;
mod sim_validate;
mod simulate;
mod tiers;

use anyhow::Context;
use clap::{Parser, Subcommand};
use cli_values::{CalibratedMedium, FrictionArg, MethodArg, PointsFormat, TierArg};
use std::path::PathBuf;

/// What the exit status says, for scripts: a run that failed (1) is told apart from a command
/// that could not start (2).
const EXIT_STATUS: &str = "Exit status: 0 when every run was processed (accepted or rejected) or the command succeeded; \
1 when some run failed or a validation test did not pass; 2 on a usage error (clap's) or a setup error \
(a missing input, an unreadable scene, no runs found).";

#[derive(Parser)]
#[command(
    name = "sandswim",
    version,
    about = "Measure and simulate undulatory swimming in sand",
    long_about = None,
    after_help = EXIT_STATUS
)]
struct Cli {
    /// Worker threads (default: all cores).
    #[arg(long, global = true)]
    threads: Option<usize>,
    /// No progress bars; only errors and the final summary.
    #[arg(long, short, global = true)]
    quiet: bool,
    /// Say more: -v what each stage decided, -vv details, -vvv everything (default: warnings;
    /// RUST_LOG sets the filter when -v is not given).
    #[arg(long, short = 'v', global = true, action = clap::ArgAction::Count)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Process run folders (or folders of runs, searched recursively) into OUT.
    Process {
        /// Run folders, or folders holding runs at any depth.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Output folder (summary.csv, one folder per run).
        #[arg(long, short)]
        out: PathBuf,
        /// Re-process runs whose outputs are complete and current.
        #[arg(long)]
        force: bool,
        /// Mid-line method.
        #[arg(long, value_enum, default_value_t = MethodArg::Auto)]
        method: MethodArg,
        /// Also write OUT/<run>/overlay.avi with the mid-line drawn on every frame.
        #[arg(long)]
        overlay_video: bool,
        /// Frames per run written with their mid-line drawn (OUT/<run>/overlay/).
        #[arg(long, default_value_t = 6)]
        overlay_frames: usize,
        /// Metadata keys (run.toml) whose values group runs in OUT/groups.csv, e.g. packing,medium.
        #[arg(long, value_delimiter = ',')]
        group_by: Vec<String>,
    },
    /// The thesis' swimming results from one tier: run its scenes and sweeps, process the renders,
    /// and write reproduction.md, reproduction.csv and one figure per thesis figure in OUT.
    Reproduce {
        /// The tier whose scenes (`*-rft.toml` or `*-dem.toml`) are run.
        #[arg(long, value_enum)]
        tier: TierArg,
        /// Folder of the scene files.
        #[arg(long, default_value = "scenes")]
        scenes: PathBuf,
        /// Output folder: runs/, processed/, reproduction.csv, reproduction.md, figures.
        #[arg(long, short)]
        out: PathBuf,
        /// Run DEM runs again even where OUT holds them finished for the same scene.
        #[arg(long)]
        force: bool,
        /// An earlier reproduction's reproduction.csv (repeatable): its runs of scenes and points
        /// not run here join this one's table and figures (a DEM sweep reproduced in parts).
        #[arg(long)]
        earlier: Vec<PathBuf>,
    },
    /// The RFT tier against the DEM on the same scenes, from a `reproduce` of each: η, bl/cycle
    /// and cost side by side, and where the RFT agrees (η within 10 %) — the table
    /// (media/tier-agreement.csv) that `tier = "auto"` chooses from.
    Tiers {
        /// `sandswim reproduce --tier rft` output (or `simulate` output of RFT scenes).
        rft_out: PathBuf,
        /// `sandswim reproduce --tier dem` output (or `simulate` output of DEM scenes).
        dem_out: PathBuf,
        /// Where the table goes (default RFT_OUT/tier-agreement.csv).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Keep the table's other rows: the pairs found here replace the rows of the same
        /// scene and point, or are added (to rerun one scene without rerunning them all).
        #[arg(long)]
        update: bool,
    },
    /// Simulated runs beside measured ones: two `process` outputs grouped by metadata, with the
    /// differences of η, A/λ, f and speed (SIM_OUT/compare.csv).
    Compare {
        /// `sandswim process` output of simulated runs.
        sim_out: PathBuf,
        /// `sandswim process` output of measured runs.
        measured_out: PathBuf,
        /// Metadata keys (run.toml) that line runs up.
        #[arg(long, value_delimiter = ',', default_value = "medium,packing")]
        by: Vec<String>,
        /// Also match runs by kinematics: KEY=TOLERANCE pairs (a fitted quantity such as
        /// amplitude_to_wavelength or frequency_hz, or a numeric metadata key); a run without a
        /// partner that close on the other side is left out and listed.
        #[arg(long = "match", value_delimiter = ',')]
        match_within: Vec<String>,
        /// Where the table goes (default SIM_OUT/compare.csv).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Simulate what was measured: each accepted run of a `process` output simulated at its own
    /// A/λ, ξ, f and body length, η predicted beside η measured (OUT/predict.csv, report.html).
    Predict {
        /// `sandswim process` output of measured runs.
        measured_out: PathBuf,
        /// Output folder: predict.csv, the scenes made (scenes/), figures, report.html.
        #[arg(long, short)]
        out: PathBuf,
        /// The tier: the tier table's choice per run (auto), or one for all.
        #[arg(long, value_enum, default_value_t = cli_values::PredictTierArg::Auto)]
        tier: cli_values::PredictTierArg,
        /// The body simulated (default: each run's run.toml `body` or `subject`).
        #[arg(long)]
        body: Option<String>,
        /// The medium (default: each run's run.toml `medium`).
        #[arg(long)]
        medium: Option<String>,
        /// Folder of the media's force laws and the tier-agreement table.
        #[arg(long, default_value = "media")]
        media: PathBuf,
        /// Metadata keys (run.toml) whose values group the runs in predict-groups.csv.
        #[arg(long, value_delimiter = ',')]
        group_by: Vec<String>,
        /// Cycles simulated per run.
        #[arg(long, default_value_t = 3.0)]
        cycles: f64,
        /// Run DEM runs again even where OUT holds their results for the same scene.
        #[arg(long)]
        force: bool,
        /// Go ahead with more than an hour of estimated DEM work.
        #[arg(long)]
        yes: bool,
    },
    /// Fit body points tracked by another program (DeepLabCut CSV, SLEAP analysis HDF5, XMALab
    /// 2D points CSV) or a sandswim midlines.csv: parts snout to tail through the same fitter, acceptance rules and
    /// outputs as `process` (OUT/summary.csv, OUT/<name>/fit.json). Lost points (under the
    /// likelihood cutoff, or untracked) are left out of their frame alone.
    Fit {
        /// The points file.
        points: PathBuf,
        /// The points file's format.
        #[arg(long, value_enum)]
        format: PointsFormat,
        /// Frame rate (frames per second): the rows of a points file are frames.
        #[arg(long)]
        fps: Option<f64>,
        /// Scale (mm per pixel) of the points.
        #[arg(long)]
        mm_per_px: Option<f64>,
        /// Body parts snout to tail, e.g. snout,neck,mid,tail (default: the file's order).
        #[arg(long, value_delimiter = ',')]
        parts: Vec<String>,
        /// DeepLabCut, SLEAP: points whose likelihood (score) is under this are lost.
        #[arg(long, default_value_t = 0.6)]
        pcutoff: f64,
        /// DeepLabCut multi-animal files: the individual to fit; SLEAP: the track.
        #[arg(long)]
        individual: Option<String>,
        /// XMALab: the camera whose points to fit (numbered from 1).
        #[arg(long, default_value_t = 1)]
        camera: usize,
        /// Flow (or belt) speed past the frame, mm/s, added to the body's own.
        #[arg(long)]
        medium_speed_mm_s: Option<f64>,
        /// Acceptance: the most the path may turn over the fitted cycles (degrees).
        #[arg(long)]
        max_turn_deg: Option<f64>,
        /// Output folder (summary.csv, one folder per points file).
        #[arg(long, short)]
        out: PathBuf,
    },
    /// Preview segmentation and mid-line on a few sampled frames of a run, with the parameters
    /// `process` would use (images and a table), to tune run.toml before a batch.
    Inspect {
        /// The run folder.
        run: PathBuf,
        /// Where the preview images go (default: RUN/inspect).
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// Frames to sample.
        #[arg(long, default_value_t = 4)]
        frames: usize,
        /// Mid-line method.
        #[arg(long, value_enum, default_value_t = MethodArg::Auto)]
        method: MethodArg,
    },
    /// Render a small study (sandfish at three frequencies in two packings, one robot), process
    /// it and draw its figures: the whole pipeline on built-in data.
    Demo {
        /// Output folder (runs/, results/, figures/).
        #[arg(long, short, default_value = "demo-out")]
        out: PathBuf,
    },
    /// Render a scene (scenes/*.toml) into run folders with ground truth (truth.json).
    Simulate {
        /// Scene file.
        scene: PathBuf,
        /// Output folder: one run folder per view (and per sweep combination).
        #[arg(long, short)]
        out: PathBuf,
        /// Run DEM runs again even where OUT holds them finished for the same scene (they are
        /// kept otherwise: a stopped sweep goes on where it stopped).
        #[arg(long)]
        force: bool,
    },
    /// Write sample runs (every frame format, plus broken runs) to try `process` on.
    SampleRuns {
        /// Folder to write the runs into.
        #[arg(long, short)]
        out: PathBuf,
        /// Frames per run.
        #[arg(long, default_value_t = 50)]
        frames: usize,
        /// Frame width and height in pixels.
        #[arg(long, default_value_t = 256)]
        size: u32,
    },
    /// The DEM granular medium: its validation suite, RFT calibration and benchmark.
    Sim {
        #[command(subcommand)]
        what: SimCommand,
    },
    /// Benchmarks that print their figures.
    Bench {
        #[command(subcommand)]
        what: BenchCommand,
    },
}

#[derive(Subcommand)]
enum SimCommand {
    /// The RFT force law of a medium from DEM drags of a body element at ψ = 0–90°:
    /// rft-MEDIUM.toml (+ .csv, .svg) in DIR.
    CalibrateRft {
        /// The medium.
        #[arg(long, value_enum)]
        medium: CalibratedMedium,
        /// A small element in a small bed, three angles (a minute or so).
        #[arg(long)]
        quick: bool,
        /// Particle–particle friction instead of the medium's (the bed is prepared with it; the
        /// files are named after it): how the law moves with μ_pp.
        #[arg(long)]
        mu_pp: Option<f64>,
        /// Particle–body friction instead of the medium's.
        #[arg(long)]
        mu_pb: Option<f64>,
        /// The grains' tangential law.
        #[arg(long, value_enum, default_value_t = FrictionArg::Spring)]
        friction: FrictionArg,
        /// The angles ψ (degrees, rising from 0 to 90) at which the element is dragged
        /// (default 0, 22.5, 45, 67.5, 90; quick 0, 45, 90).
        #[arg(long, value_delimiter = ',')]
        angles: Option<Vec<f64>>,
        /// Output folder (rft-MEDIUM.toml, .csv, .svg; beds/ kept for reruns).
        #[arg(long)]
        out: std::path::PathBuf,
    },
    /// Fits the smooth force law to a law's DEM table (what `calibrate-rft` does after its
    /// drags) and writes the law with its `[fit]`: parameters and residuals.
    FitRft {
        /// The law (TOML, from `sandswim sim calibrate-rft`).
        law: std::path::PathBuf,
        /// Where to write the fitted law (default: over LAW).
        #[arg(long)]
        out: Option<std::path::PathBuf>,
    },
    /// The drags a DEM swim's segments felt (each run's segments.csv) binned by ψ, the smooth
    /// law fitted to them, and the law written beside the lone element's it is compared with.
    SwimLaw {
        /// DEM run folders (`simulate` of a DEM scene: the folders holding segments.csv, or
        /// any folder above them).
        #[arg(required = true)]
        runs: Vec<std::path::PathBuf>,
        /// The lone element's law (`calibrate-rft`'s) for the same medium: its element, depth
        /// and head drag are kept, and its drags printed beside the swim's.
        #[arg(long)]
        law: std::path::PathBuf,
        /// Bins of ψ over 0–90°.
        #[arg(long, default_value_t = 10)]
        bins: usize,
        /// Where the law goes (TOML); its bins go beside it (.csv) with a figure (.svg).
        #[arg(long)]
        out: std::path::PathBuf,
    },
    /// The DEM validation suite (binary collision, packing, rod drag, wedge drag, sphere impact,
    /// time-step convergence): tables, figures and validation.md in DIR; exits 1 on a failure.
    Validate {
        /// Small versions of every test (under about a minute).
        #[arg(long)]
        quick: bool,
        /// Run only these tests (numbers 1–6, comma separated), e.g. `--only 3,6`; the report
        /// then lists only them.
        #[arg(long, value_delimiter = ',')]
        only: Vec<usize>,
        /// The beds' seed: another seed, another sample of every bed and drag (give each seed
        /// its own --out).
        #[arg(long, default_value_t = sandswim_experiments::validation::SEED)]
        seed: u64,
        /// Output folder (validation.md, tables, figures; beds/ and trials/ kept for reruns).
        #[arg(long)]
        out: std::path::PathBuf,
    },
    /// Milliseconds per simulated cycle of the RFT tier (the sandfish, one thread); the last line
    /// is `ms_per_cycle=<number>`.
    BenchRft {
        /// Segments of the sandfish.
        #[arg(long, default_value_t = 50)]
        segments: usize,
        /// Instants per cycle at which the balance is solved (default: as scenes do, 1.6 N + 40
        /// for N segments).
        #[arg(long)]
        instants: Option<usize>,
        /// Cycles simulated (the figure is their mean).
        #[arg(long, default_value_t = 200)]
        repeats: usize,
        /// The force law (TOML, from `sandswim sim calibrate-rft`).
        #[arg(long, default_value = "media/rft-glass-3mm.toml")]
        law: std::path::PathBuf,
    },
    /// Particle-steps per second on the LIGGGHTS benchmark bed (bench/liggghts-bed.in):
    /// settles S steps, then times S; the last line is `particle_steps_per_s=<number>`.
    Bench {
        /// Grains in the bed (29 184 is LIGGGHTS' benchmark bed).
        #[arg(long, default_value_t = 29184)]
        particles: usize,
        /// Steps to settle, then the same number timed.
        #[arg(long, default_value_t = 4000)]
        steps: usize,
    },
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Frames/s of decoding each input format (one thread, decode only).
    Ingest {
        /// Frames per format.
        #[arg(long, default_value_t = 500)]
        frames: usize,
        /// Frame width and height in pixels.
        #[arg(long, default_value_t = 512)]
        size: u32,
        /// Also write the table as Markdown to this file.
        #[arg(long)]
        markdown: Option<PathBuf>,
    },
    /// The whole `sandswim process` timed as a user times it (a child process, start to exit) on
    /// one rendered run and on a batch, with where the time went; prints frames_per_s= last.
    Process {
        /// Runs in the batch (rendered once, kept in the system's temporary folder).
        #[arg(long, default_value_t = 50)]
        runs: usize,
        /// Frames per run.
        #[arg(long, default_value_t = 300)]
        frames: usize,
        /// Frame width and height (px).
        #[arg(long, default_value_t = 512)]
        size: u32,
        /// Frame format: png, tiff, avi (uncompressed) or mcap (PNG payloads), or any format
        /// `simulate` writes.
        #[arg(long, default_value = "png")]
        format: String,
    },
    /// The side view on rendered sagittal dives: depth, pitch, entry angle, time to bury and
    /// vertical displacement per cycle against the truth, as the entry angle, pixel size and
    /// dose vary.
    SideView {
        /// Seeds per condition.
        #[arg(long, default_value_t = 2)]
        seeds: u64,
        /// Also write the table as Markdown to this file.
        #[arg(long)]
        markdown: Option<PathBuf>,
    },
    /// The fitter on rendered runs: accuracy and 95 % interval coverage over seeded renders at
    /// default settings, and the failure boundary against noise, frames per cycle, cycles
    /// observed, A/λ and ξ.
    Fitting {
        /// Seeded renders at default settings for the coverage figure.
        #[arg(long, default_value_t = 40)]
        runs: usize,
        /// Seeds per sweep condition.
        #[arg(long, default_value_t = 2)]
        sweep_seeds: u64,
        /// Also write the tables as Markdown to this file.
        #[arg(long)]
        markdown: Option<PathBuf>,
        /// Also write each coverage run's errors and standard errors to this CSV.
        #[arg(long)]
        per_run: Option<PathBuf>,
    },
    /// Each mid-line method's time per frame and error on rendered runs at several doses, and
    /// where each breaks (on --threads threads, decode included).
    Tracking {
        /// Frames per run.
        #[arg(long, default_value_t = 120)]
        frames: usize,
        /// Also write the tables as Markdown to this file.
        #[arg(long)]
        markdown: Option<PathBuf>,
        /// Also write the speed–accuracy chart as SVG to this file.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// Frames/s of rendering a 512x512 dorsal x-ray of the sandfish (one thread).
    Render {
        /// Frames to render.
        #[arg(long, default_value_t = 500)]
        frames: usize,
    },
}

fn main() {
    let cli = Cli::parse();
    logging::init(cli.verbose, cli.quiet);
    match run(cli) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("sandswim: error: {e:#}");
            std::process::exit(2);
        }
    }
}

/// Runs the command on a thread of its pool: the steppers' parallel loops then start as work
/// on the calling worker instead of each being handed to the pool from outside and waited for
/// (a wake-up and a sleep per loop, which small beds step thousands of times a second).
fn run(cli: Cli) -> anyhow::Result<i32> {
    if cli.threads == Some(0) {
        anyhow::bail!("--threads must be at least 1");
    }
    // 0: rayon's default (the machine's cores, or RAYON_NUM_THREADS).
    let pool = rayon::ThreadPoolBuilder::new().num_threads(cli.threads.unwrap_or(0)).build().context("cannot start the thread pool")?;
    pool.install(|| run_command(cli))
}

fn run_command(cli: Cli) -> anyhow::Result<i32> {
    match cli.command {
        Command::Process { inputs, out, force, method, overlay_video, overlay_frames, group_by } => {
            let opts = sandswim_tracking::TrackOptions { method: method.method(), overlay_video, overlay_frames, ..Default::default() };
            process::process(&inputs, &out, force, &opts, &group_by, cli.quiet).map(|(code, _)| code)
        }
        Command::Reproduce { tier, scenes, out, force, earlier } => {
            reproduce::reproduce(tier.name(), &scenes, &out, cli.quiet, force, &earlier)
        }
        Command::Tiers { rft_out, dem_out, out, update } => tiers::tiers(&rft_out, &dem_out, out.as_deref(), update),
        Command::Compare { sim_out, measured_out, by, match_within, out } => {
            compare::compare(&sim_out, &measured_out, &by, &compare::parse_match(&match_within)?, out.as_deref())
        }
        Command::Demo { out } => demo::demo(&out, cli.quiet),
        Command::Predict { measured_out, out, tier, body, medium, media, group_by, cycles, force, yes } => {
            let body = match body.as_deref() {
                None => None,
                Some(b) => Some(sandswim_sim::BodyKind::parse(b).ok_or_else(|| {
                    anyhow::anyhow!("--body {b}: not one of {}", sandswim_sim::BodyKind::ALL.map(|k| k.name()).join(", "))
                })?),
            };
            anyhow::ensure!(cycles >= 1.0, "--cycles {cycles}: at least one whole cycle is needed for a speed");
            let opts = predict::PredictOptions { tier, body, medium, media, group_by, cycles, force, yes, quiet: cli.quiet };
            predict::predict(&measured_out, &out, &opts)
        }
        Command::Fit { points, format, fps, mm_per_px, parts, pcutoff, individual, camera, medium_speed_mm_s, max_turn_deg, out } => {
            let opts = fit_points::PointsOptions {
                format: format.name().to_string(),
                fps,
                mm_per_px,
                parts,
                pcutoff,
                individual,
                camera,
                medium_speed_mm_s,
                max_turn_deg,
            };
            fit_points::fit_points(&points, &out, &opts, cli.quiet)
        }
        Command::Inspect { run, out, frames, method } => process::inspect(&run, out.as_deref(), frames, method.method()),
        Command::SampleRuns { out, frames, size } => {
            anyhow::ensure!(frames >= 3, "--frames must be at least 3");
            let runs = sandswim_ingest::sample_runs::write_mixed_study(&out, frames, size)?;
            if !cli.quiet {
                println!("wrote {} sample runs under {}", runs.len(), out.display());
            }
            Ok(0)
        }
        Command::Bench { what: BenchCommand::Ingest { frames, size, markdown } } => {
            bench::ingest(frames, size, markdown.as_deref(), cli.quiet)?;
            Ok(0)
        }
        Command::Bench { what: BenchCommand::Process { runs, frames, size, format } } => {
            let format = bench_process::bench_format(&format)
                .with_context(|| format!("--format: `{format}` is not one of png, tiff, avi, mcap (or another run format)"))?;
            bench_process::process(runs, frames, size, format, cli.quiet)?;
            Ok(0)
        }
        Command::Bench { what: BenchCommand::Tracking { frames, markdown, svg } } => {
            anyhow::ensure!(frames >= 20, "--frames must be at least 20");
            bench::tracking(frames, markdown.as_deref(), svg.as_deref())?;
            Ok(0)
        }
        Command::Sim { what: SimCommand::CalibrateRft { medium, quick, mu_pp, mu_pb, friction, angles, out } } => {
            sim_calibrate::calibrate_rft(medium.name(), quick, mu_pp, mu_pb, friction.law(), angles, &out, cli.quiet)?;
            Ok(0)
        }
        Command::Sim { what: SimCommand::FitRft { law, out } } => {
            sim_calibrate::fit_rft(&law, out.as_deref().unwrap_or(&law))?;
            Ok(0)
        }
        Command::Sim { what: SimCommand::SwimLaw { runs, law, bins, out } } => {
            sim_calibrate::swim_law(&runs, &law, bins, &out)?;
            Ok(0)
        }
        Command::Sim { what: SimCommand::BenchRft { segments, instants, repeats, law } } => {
            sim_bench_rft::bench_rft(segments, instants, repeats, &law, cli.quiet)?;
            Ok(0)
        }
        Command::Sim { what: SimCommand::Validate { quick, only, seed, out } } => {
            sim_validate::validate(quick, &only, seed, &out, cli.quiet)
        }
        Command::Sim { what: SimCommand::Bench { particles, steps } } => {
            sim_bench::bench(particles, steps, cli.quiet)?;
            Ok(0)
        }
        Command::Bench { what: BenchCommand::Fitting { runs, sweep_seeds, markdown, per_run } } => {
            anyhow::ensure!(runs >= 1 && sweep_seeds >= 1, "--runs and --sweep-seeds must be at least 1");
            bench_fitting::fitting(runs, sweep_seeds, markdown.as_deref(), per_run.as_deref(), cli.quiet)?;
            Ok(0)
        }
        Command::Bench { what: BenchCommand::SideView { seeds, markdown } } => {
            anyhow::ensure!(seeds >= 1, "--seeds must be at least 1");
            bench_side_view::side_view(seeds, markdown.as_deref(), cli.quiet)?;
            Ok(0)
        }
        Command::Bench { what: BenchCommand::Render { frames } } => {
            bench::render(frames)?;
            Ok(0)
        }
        Command::Simulate { scene, out, force } => simulate::simulate(&scene, &out, cli.quiet, force),
    }
}

#[cfg(test)]
mod tests {
    use super::Cli;
    use clap::CommandFactory;

    /// Every argument of every command says what it is (`--help` shows it).
    #[test]
    fn every_argument_has_help_text() {
        fn walk(cmd: &clap::Command, path: &str, missing: &mut Vec<String>) {
            for arg in cmd.get_arguments() {
                let id = arg.get_id().as_str();
                if id != "help" && id != "version" && arg.get_help().is_none() {
                    missing.push(format!("{path} {id}"));
                }
            }
            for sub in cmd.get_subcommands() {
                if sub.get_about().is_none() {
                    missing.push(format!("{path} {} (the command)", sub.get_name()));
                }
                walk(sub, &format!("{path} {}", sub.get_name()), missing);
            }
        }
        let mut missing = Vec::new();
        walk(&Cli::command(), "sandswim", &mut missing);
        assert!(missing.is_empty(), "without help text: {missing:?}");
        Cli::command().debug_assert();
    }
}
