//! Argument parsing and dispatch of the `dmoc` program.

use clap::{Parser, Subcommand};

/// `println!` that stops printing quietly when standard output is closed
/// (`dmoc solve … --out r.json | head -1`) instead of panicking: the command
/// still writes its files and ends with the exit code of its result.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

mod common;
mod fish;
mod fish_validate;
mod progress;
mod simulate;
mod solve;

pub use common::CliError;

/// dmoc: discrete mechanics and optimal control.
#[derive(Parser, Debug)]
#[command(name = "dmoc", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Progress lines on standard error while solving (each batch of
    /// starts, each round of basin hopping): `auto` prints them when
    /// standard error is a terminal.
    #[arg(long, value_enum, global = true, default_value = "auto")]
    progress: progress::When,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// List the problem files.
    List,
    /// Simulate a problem file with the variational integrator (zero controls).
    Simulate(simulate::Args),
    /// Solve a problem file's optimal control problem.
    Solve(solve::Args),
    /// The knifefish prey strike (Postlethwaite et al. 2009).
    #[command(subcommand)]
    Fish(fish::Command),
    /// Check a problem file's exact derivatives against finite differences.
    Check {
        /// The problem file, e.g. `pendulum`.
        problem: String,
        /// Random points to check.
        #[arg(long, default_value_t = 5)]
        points: usize,
        /// Parameter values, `name=value` (repeatable).
        #[arg(long = "param", value_parser = common::parse_param)]
        params: Vec<(String, f64)>,
    },
}

/// Runs the program; returns the exit code.
pub fn run() -> i32 {
    let cli = Cli::parse();
    progress::install(cli.progress);
    let outcome = match cli.command {
        Command::List => list(),
        Command::Simulate(a) => simulate::run(a),
        Command::Solve(a) => solve::run(a),
        Command::Fish(c) => fish::run(c),
        Command::Check {
            problem,
            points,
            params,
        } => check(&problem, points, &params),
    };
    match outcome {
        Ok(code) => code,
        Err(e) => {
            use std::io::Write as _;
            let _ = writeln!(std::io::stderr().lock(), "dmoc: error: {e}");
            2
        }
    }
}

fn list() -> Result<i32, CliError> {
    say!(
        "{:<18} {:>6} {:>8}  description",
        "problem",
        "coords",
        "controls"
    );
    for e in dmoc::problems::registry::registry() {
        let first_line = e.info.doc.lines().next().unwrap_or("");
        say!(
            "{:<18} {:>6} {:>8}  {first_line}",
            e.key,
            e.info.nq(),
            e.info.nu()
        );
    }
    Ok(0)
}

fn check(problem: &str, points: usize, params: &[(String, f64)]) -> Result<i32, CliError> {
    let entry = common::find(problem)?;
    let sys = entry.build(params).map_err(|e| CliError(e.to_string()))?;
    let bad = dmoc::fd_check::check_system(sys.as_ref(), points, 1, 1e-6);
    if bad.is_empty() {
        say!(
            "{problem}: every jet agrees with central differences at {points} random points (relative 1e-6)"
        );
        Ok(0)
    } else {
        for m in bad.iter().take(20) {
            say!("{m}");
        }
        say!("{problem}: {} mismatches", bad.len());
        Ok(1)
    }
}
