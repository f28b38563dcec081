//! The libraries' log events (`tracing`), printed above the progress bars on stderr.
//!
//! Warnings show by default; `-v` adds what each stage decided (info), `-vv` the details
//! (debug), `-vvv` everything (trace). Without `-v`, `RUST_LOG` sets the filter as a list of
//! `target=level` and a bare default level (e.g. `RUST_LOG=warn,sandswim_tracking=debug`);
//! `--quiet` shows errors only.

use std::io::Write;
use tracing_subscriber::filter::Targets;
use tracing_subscriber::layer::SubscriberExt;
use tracing_subscriber::util::SubscriberInitExt;

/// The filter for `-v` counted `verbose` times, `RUST_LOG` (`rust_log`) and `--quiet`.
pub fn filter(verbose: u8, quiet: bool, rust_log: Option<&str>) -> String {
    match (quiet, verbose, rust_log) {
        (true, _, _) => "error".into(),
        (false, 0, Some(spec)) if !spec.trim().is_empty() => spec.into(),
        (false, 0, _) => "warn".into(),
        (false, 1, _) => "info".into(),
        (false, 2, _) => "debug".into(),
        _ => "trace".into(),
    }
}

/// Installs the subscriber for the whole process.
pub fn init(verbose: u8, quiet: bool) {
    let spec = filter(verbose, quiet, std::env::var("RUST_LOG").ok().as_deref());
    let filter: Targets = spec.parse().unwrap_or_else(|e| {
        eprintln!("sandswim: warning: RUST_LOG={spec:?} is not a filter ({e}); showing warnings");
        Targets::new().with_default(tracing::Level::WARN)
    });
    let lines = tracing_subscriber::fmt::layer()
        .with_target(verbose >= 2)
        .without_time()
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_writer(LogLine::default);
    let _ = tracing_subscriber::registry().with(lines).with(filter).try_init();
}

/// One event's text, printed when the formatter is done with it: above the bars while they
/// are drawn, else straight to stderr.
#[derive(Default)]
struct LogLine(Vec<u8>);

impl Write for LogLine {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Drop for LogLine {
    fn drop(&mut self) {
        let text = String::from_utf8_lossy(&self.0);
        let text = text.trim_end_matches('\n');
        if text.is_empty() {
            return;
        }
        let bars = crate::progress::bars();
        if bars.is_hidden() {
            let _ = writeln!(std::io::stderr(), "{text}");
        } else {
            let _ = bars.println(text);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::filter;

    #[test]
    fn verbosity_rust_log_and_quiet_pick_the_level() {
        assert_eq!(filter(0, false, None), "warn");
        assert_eq!(filter(1, false, None), "info");
        assert_eq!(filter(2, false, Some("sandswim_dem=trace")), "debug", "-v wins over RUST_LOG");
        assert_eq!(filter(0, false, Some("sandswim_tracking=debug")), "sandswim_tracking=debug");
        assert_eq!(filter(0, false, Some(" ")), "warn");
        assert_eq!(filter(3, true, Some("trace")), "error", "--quiet silences all but errors");
        assert_eq!(filter(5, false, None), "trace");
    }
}
