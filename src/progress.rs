//! Progress bars: one for the runs, one per run in flight; hidden with `--quiet`.

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

pub struct Progress {
    multi: MultiProgress,
    quiet: bool,
}

/// The one set of bars of the process: every [`Progress`] draws into it, and log lines
/// ([`crate::logging`]) print above it.
pub fn bars() -> &'static MultiProgress {
    static BARS: std::sync::OnceLock<MultiProgress> = std::sync::OnceLock::new();
    BARS.get_or_init(MultiProgress::new)
}

impl Progress {
    pub fn new(quiet: bool) -> Progress {
        let multi = bars().clone();
        if quiet {
            multi.set_draw_target(ProgressDrawTarget::hidden());
        }
        Progress { multi, quiet }
    }

    /// The overall bar over `n` items.
    pub fn overall(&self, n: usize, what: &str) -> ProgressBar {
        let bar = self.multi.add(ProgressBar::new(n as u64));
        bar.set_style(
            ProgressStyle::with_template(&format!(
                "{{bar:30.cyan/blue}} {{pos}}/{{len}} {what} [{{elapsed_precise}}, ETA {{eta}}] {{msg}}"
            ))
            .expect("valid template"),
        );
        bar
    }

    /// A bar for one task of `len` steps (a spinner when the length is unknown).
    pub fn task(&self, name: &str, len: Option<usize>) -> ProgressBar {
        let bar = match len {
            Some(n) => ProgressBar::new(n as u64),
            None => ProgressBar::new_spinner(),
        };
        let bar = self.multi.add(bar);
        let style = match len {
            Some(_) => ProgressStyle::with_template("  {prefix:30!} {bar:20} {pos}/{len} frames {per_sec}"),
            None => ProgressStyle::with_template("  {prefix:30!} {spinner} {pos} frames {per_sec}"),
        };
        bar.set_style(style.expect("valid template"));
        bar.set_prefix(name.to_owned());
        bar
    }

    /// Prints a line above the bars (on stdout when they are not drawn: no terminal).
    pub fn println(&self, line: &str) {
        if self.quiet {
            return;
        }
        if self.multi.is_hidden() {
            println!("{line}");
        } else {
            let _ = self.multi.println(line);
        }
    }

    /// A warning above the bars (on stderr when they are not drawn), even with `--quiet`.
    pub fn warn(&self, line: &str) {
        if self.multi.is_hidden() {
            eprintln!("warning: {line}");
        } else {
            let _ = self.multi.println(format!("warning: {line}"));
        }
    }

    /// Whether the bars are not drawn (`--quiet`, or no terminal to draw them on).
    pub fn is_hidden(&self) -> bool {
        self.multi.is_hidden()
    }

    /// Where a long run's messages go (a DEM swim's clock, its bed's progress), each prefixed
    /// with `label`: the bar's message, a new kind of message also printed above it. Without a
    /// terminal the bar is not drawn and they go to the log instead — a repeat of the last kind
    /// (its text up to the first digit) at most every half minute, any other at once.
    pub fn teller<'a>(&'a self, bar: &'a ProgressBar, label: String) -> impl FnMut(&str) + Send + 'a {
        let mut logged: Option<(std::time::Instant, String)> = None;
        move |m: &str| {
            let line = format!("{label}: {m}");
            let kind: String = m.chars().take_while(|c| !c.is_ascii_digit()).collect();
            let repeat = logged.as_ref().is_some_and(|(at, last)| *last == kind && at.elapsed().as_secs() < 30);
            if self.is_hidden() && !self.quiet {
                if !repeat {
                    eprintln!("{line}");
                    logged = Some((std::time::Instant::now(), kind));
                }
            } else {
                if logged.as_ref().is_some_and(|(_, last)| *last != kind) && !self.quiet {
                    bar.println(&line);
                }
                logged = Some((std::time::Instant::now(), kind));
                bar.set_message(line);
            }
        }
    }
}
