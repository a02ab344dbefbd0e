//! Progress lines on standard error: what the library reports through the
//! `log` facade while it works (each multistart batch, hop round and the
//! head-only proxies: how many starts, how many optimal, the best so far),
//! stamped with the time since the program started.
//!
//! What does not live here: the solver's iteration log (`--verbose`, printed
//! by the SQP itself) and the final summary.

use std::io::IsTerminal;
use std::io::Write as _;
use std::time::Instant;

/// When to print progress lines.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum When {
    /// When standard error is a terminal.
    Auto,
    /// Always.
    Always,
    /// Never.
    Never,
}

/// The logger: `dmoc` library records of level info and above, to standard error.
struct Progress {
    t0: Instant,
}

impl log::Log for Progress {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.level() <= log::Level::Info && metadata.target().starts_with("dmoc")
    }

    fn log(&self, record: &log::Record) {
        if self.enabled(record.metadata()) {
            // A closed standard error ends the progress lines, not the solve.
            let _ = writeln!(
                std::io::stderr().lock(),
                "[{:7.2} s] {}",
                self.t0.elapsed().as_secs_f64(),
                record.args()
            );
        }
    }

    fn flush(&self) {}
}

/// Installs the progress logger if `when` asks for it.
pub fn install(when: When) {
    let on = match when {
        When::Auto => std::io::stderr().is_terminal(),
        When::Always => true,
        When::Never => false,
    };
    if !on {
        return;
    }
    let logger: &'static Progress = Box::leak(Box::new(Progress { t0: Instant::now() }));
    // Only fails if a logger is installed already (the program installs one).
    if log::set_logger(logger).is_ok() {
        log::set_max_level(log::LevelFilter::Info);
    }
}
