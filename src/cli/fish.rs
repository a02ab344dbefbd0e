//! `dmoc fish`: the knifefish prey strike — solve, body constants, validation.

use std::path::{Path, PathBuf};

use dmoc::multistart::MAX_STARTS;
use dmoc::plot::{Chart, Series, write_svg};
use dmoc::problems::fish::body::Body;
use dmoc::problems::fish::instance::{self, Actuation, FishInstance};
use dmoc::problems::fish::reachability;
use dmoc::problems::fish::solve::{self, Starts, StrikeResult, TrajectoryGuess};
use dmoc::sqp::{Settings, Status};
use dmoc::transcription::{Guess, MAX_NODES};

use super::common::{CliError, write_file};

/// `dmoc fish` subcommands.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Solve a strike (default: the reference instance of spec §7).
    Strike(StrikeArgs),
    /// Print the body constants of an ellipsoid (spec §1).
    Body {
        /// Semi-axes `L1,L2,L3` in cm.
        #[arg(long, value_delimiter = ',', required = true)]
        semi_axes: Vec<f64>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Check the discretization against a Runge–Kutta integration and an independent inverse (spec §6).
    Validate(ValidateArgs),
}

/// Actuation modes on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum Mode {
    /// All six controls.
    Full,
    /// No sway, no yaw: F2 = T3 = 0.
    Rua,
    /// No surge, no roll: F1 = T1 = 0.
    Eua,
}

/// Arguments of `dmoc fish strike`.
#[derive(clap::Args, Debug)]
pub struct StrikeArgs {
    /// A fish instance (TOML); default: the embedded reference instance.
    instance: Option<PathBuf>,
    /// Number of nodes N.
    #[arg(long)]
    nodes: Option<usize>,
    /// Actuation mode (overrides the instance's).
    #[arg(long, value_enum)]
    mode: Option<Mode>,
    /// Initial guess: `linear`, `quadratic`, or a result JSON file to start from (resampled to N).
    #[arg(long)]
    guess: Option<String>,
    /// Number of starts of the multistart: the twelve shaped ones first, then seeded random perturbations of the straight line (random-1, random-2, …) for a wider search (default 8 fully actuated; 12 underactuated; 27 without a surge force at a fixed duration; 17 for a head-only terminal; plus 8 pitch-over turns, fully actuated or without a surge force, when the heading turns by 0.9 rad or more; plus 4 random starts, fully actuated on fewer than 40 nodes and with at least 8 starts; 1 with --guess).
    #[arg(long)]
    multistart: Option<usize>,
    /// Perturbed starts per round of basin hopping after the multistart:
    /// smooth bumps around the best optimum so far, solved, the centre moved
    /// to a cheaper one; rounds until two in a row find nothing cheaper, at
    /// most 6 (default 8; 16 without a surge force and for a head-only
    /// terminal; 0: no hopping; a single --guess never hops).
    #[arg(long)]
    hops: Option<usize>,
    /// Run the multistart on the instance's own nodes even above 40 (by
    /// default a finer instance is solved by continuation in N: the
    /// multistart at 40 nodes, then its best three distinct optima, and the
    /// cheapest resolved one if those all look under-resolved, refined on
    /// grids twice as fine at a time).
    #[arg(long)]
    no_continuation: bool,
    /// Skip the resolution check: by default the optimum is refined once on
    /// 2N − 1 nodes (25 iterations, from its trajectory and multipliers,
    /// and up to 100 more while its objective stays within 2 %) and called
    /// under-resolved, with a warning, when its objective moves by more
    /// than 2 % or the refinement does not converge.
    #[arg(long)]
    no_resolution_check: bool,
    /// When the cheapest optimum found is under-resolved, check the next
    /// three cheapest distinct ones and report the first resolved one (the
    /// one passed over goes to `passed_over` in the JSON, with a warning).
    #[arg(long, conflicts_with = "no_resolution_check")]
    prefer_resolved: bool,
    /// Write the result as JSON.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write the trajectory as CSV.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write an SVG plot of positions, angles, forces and torques.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Print the solver's iteration log.
    #[arg(long)]
    verbose: bool,
    /// Solve this many times in this process and report the fastest (a
    /// benchmark aid: warm caches, as a peer's in-process repeats; the
    /// solves are deterministic, so every repeat gives the same result).
    #[arg(long, default_value_t = 1)]
    repeat: usize,
}

/// Arguments of `dmoc fish validate`.
#[derive(clap::Args, Debug)]
pub struct ValidateArgs {
    /// A fish instance (TOML); default: the embedded reference instance.
    pub instance: Option<PathBuf>,
    /// The node counts to compare.
    #[arg(long, value_delimiter = ',', default_value = "5,10,20,40,80")]
    pub nodes: Vec<usize>,
    /// Write the table as CSV.
    #[arg(long, default_value = "validation.csv")]
    pub csv: PathBuf,
    /// Write the convergence plot as SVG.
    #[arg(long, default_value = "validation.svg")]
    pub plot: PathBuf,
}

/// Runs `dmoc fish ...`.
pub fn run(c: Command) -> Result<i32, CliError> {
    match c {
        Command::Strike(a) => strike(a),
        Command::Body { semi_axes, json } => body(&semi_axes, json),
        Command::Validate(a) => super::fish_validate::run(a),
    }
}

/// The instance from a file or the reference instance.
pub fn load(path: Option<&Path>) -> Result<FishInstance, CliError> {
    match path {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| CliError(format!("cannot read {}: {e}", p.display())))?;
            Ok(instance::parse(&text, &p.display().to_string())?)
        }
        None => Ok(instance::parse(
            instance::REFERENCE_INSTANCE,
            "the reference instance",
        )?),
    }
}

/// Rejects boundary data no trajectory can meet (`fish::reachability`),
/// naming the instance.
pub fn check_reachable(inst: &FishInstance, path: Option<&Path>) -> Result<(), CliError> {
    reachability::check(inst).map_err(|why| {
        let origin = path.map_or("the reference instance".to_string(), |p| {
            p.display().to_string()
        });
        CliError(format!("{origin}: the strike is impossible: {why}"))
    })
}

fn body(l: &[f64], json: bool) -> Result<i32, CliError> {
    let [a, b, c] = l else {
        return Err(CliError(format!(
            "--semi-axes needs three lengths L1,L2,L3, got {}",
            l.len()
        )));
    };
    let body = Body::from_semi_axes([*a, *b, *c])?;
    if json {
        say!(
            "{}",
            serde_json::to_string_pretty(&body).map_err(|e| CliError(e.to_string()))?
        );
    } else {
        say!("{}", body.summary().trim_end());
    }
    Ok(0)
}

fn strike(a: StrikeArgs) -> Result<i32, CliError> {
    let mut inst = load(a.instance.as_deref())?;
    if let Some(n) = a.nodes {
        if !(3..=MAX_NODES).contains(&n) {
            return Err(CliError(format!(
                "--nodes must be at least 3 and at most {MAX_NODES}, got {n}"
            )));
        }
        inst = inst.with_nodes(n);
    }
    if let Some(m) = a.mode {
        inst = inst.with_actuation(match m {
            Mode::Full => Actuation::FULL,
            Mode::Rua => Actuation::RUA,
            Mode::Eua => Actuation::EUA,
        });
    }
    check_reachable(&inst, a.instance.as_deref())?;
    let starts = match (a.guess.as_deref(), a.multistart) {
        (None, k) => {
            let k = k.unwrap_or_else(|| solve::default_starts(&inst));
            if a.no_continuation {
                Starts::Multistart(k)
            } else {
                Starts::Continuation(k)
            }
        }
        (Some(g), k) => {
            if k.is_some_and(|k| k != 1) {
                return Err(CliError(
                    "--guess gives a single start: use it with --multistart 1 or alone".into(),
                ));
            }
            match g {
                "linear" => Starts::Single(Guess::Linear),
                "quadratic" => Starts::Single(Guess::Quadratic),
                file => Starts::Trajectory(read_guess(Path::new(file))?),
            }
        }
    };
    if a.multistart == Some(0) {
        return Err(CliError("--multistart needs at least 1 start".into()));
    }
    if a.multistart.is_some_and(|k| k > MAX_STARTS) {
        return Err(CliError(format!(
            "--multistart takes at most {MAX_STARTS} starts"
        )));
    }
    if a.repeat == 0 {
        return Err(CliError("--repeat needs at least 1 solve".into()));
    }
    let settings = Settings {
        verbose: a.verbose,
        ..Settings::default()
    };
    let mut hopping = solve::hopping(&inst);
    if let Some(h) = a.hops {
        if a.guess.is_some() {
            return Err(CliError(
                "--hops hops around a multistart's optimum: not with --guess".into(),
            ));
        }
        hopping.hops = h;
    }
    let mut r = solve::solve_hopping(&inst, &starts, &settings, Some(&hopping))?;
    for _ in 1..a.repeat {
        let again = solve::solve_hopping(&inst, &starts, &settings, Some(&hopping))?;
        if again.best.objective.to_bits() != r.best.objective.to_bits() {
            return Err(CliError(format!(
                "--repeat: a repeated solve reached objective {} instead of {} (nondeterminism)",
                again.best.objective, r.best.objective
            )));
        }
        if again.best.solve_seconds < r.best.solve_seconds {
            r = again;
        }
    }
    // A check that cannot run costs the solve nothing but a warning.
    if !a.no_resolution_check {
        match solve::check_resolution(&inst, &mut r, &settings) {
            Err(e) => r
                .warnings
                .push(format!("the resolution check could not run: {e}")),
            Ok(()) if a.prefer_resolved => {
                if let Err(e) = solve::prefer_resolved(&inst, &mut r, &settings) {
                    r.warnings.push(format!(
                        "the search for a resolved optimum could not run: {e}"
                    ));
                }
            }
            Ok(()) => {}
        }
    }
    // What reading the file changed comes first among the warnings.
    r.warnings.splice(0..0, inst.notes.iter().cloned());
    summary(&inst, &r);
    if let Some(p) = &a.out {
        write_file(
            p,
            &serde_json::to_string_pretty(&r).map_err(|e| CliError(e.to_string()))?,
        )?;
    }
    if let Some(p) = &a.csv {
        let mut buf = Vec::new();
        r.best
            .write_csv(&mut buf)
            .map_err(|e| CliError(e.to_string()))?;
        write_file(p, &String::from_utf8_lossy(&buf))?;
    }
    if let Some(p) = &a.plot {
        plot_strike(p, &r)?;
    }
    Ok(if r.best.status == Status::Optimal {
        0
    } else {
        1
    })
}

fn read_guess(path: &Path) -> Result<TrajectoryGuess, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError(format!("cannot read {}: {e}", path.display())))?;
    serde_json::from_str(&text).map_err(|e| {
        CliError(format!(
            "{}: not a result file with t, q and u ({e})",
            path.display()
        ))
    })
}

fn fmt_vec(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.6}")).collect();
    format!("({})", parts.join(", "))
}

/// A figure with six decimals, or with ten significant digits when it is
/// too small or too large for that to show it.
fn fmt_value(v: f64) -> String {
    if v != 0.0 && !(1e-3..1e9).contains(&v.abs()) {
        format!("{v:.9e}")
    } else {
        format!("{v:.6}")
    }
}

/// `8`, or `1/1024` for a power of two below one.
fn fmt_power_of_two(v: f64) -> String {
    if v < 1.0 {
        format!("1/{}", 1.0 / v)
    } else {
        format!("{v}")
    }
}

fn summary(inst: &FishInstance, r: &StrikeResult) {
    let b = &r.best;
    say!(
        "fish strike ({:?}, {} actuation, N = {}): {}",
        inst.variant,
        inst.actuation.name,
        inst.spec.nodes,
        b.status
    );
    say!(
        "  cost C_d = {}  (objective {})   {} iterations, {:.2} ms",
        fmt_value(b.cost),
        fmt_value(b.objective),
        b.iterations,
        1e3 * b.solve_seconds
    );
    let starts = &r.starts[..r.starts.len() - r.hops];
    let runs = if r.hops == 0 {
        format!("{} starts", starts.len())
    } else {
        format!("{} starts and {} hops", starts.len(), r.hops)
    };
    say!(
        "  best of {runs}: {} — reached by {} of {} ({:.1} ms in all)",
        r.best_start,
        r.reached_best,
        r.starts.len(),
        1e3 * r.total_seconds
    );
    if r.starts.len() > 1 {
        // The starts one line each, then the hops one line per round.
        for s in starts {
            say!("{}", super::common::start_line(s));
        }
    }
    if !r.hop_rounds.is_empty() {
        let grid = if r.hops == 0 { " (coarse grid)" } else { "" };
        for (i, h) in r.hop_rounds.iter().enumerate() {
            say!("{}", super::common::round_line(i, grid, h));
        }
    }
    say!(
        "  duration {} s, h = {} s",
        fmt_value(b.duration),
        fmt_value(b.h)
    );
    if let Some(u) = &r.solver_units {
        say!(
            "  solved in units of {} cm and {} s: as the similar strike of a fish of ordinary size (figures in cm and s)",
            fmt_power_of_two(u.length),
            fmt_power_of_two(u.time)
        );
    }
    say!("  final velocity q̇_F = {}", fmt_vec(&b.final_qdot));
    say!("  final nose = {}", fmt_vec(&r.final_nose));
    say!(
        "  primal infeasibility {:.2e}, dual infeasibility {:.2e}",
        b.primal_infeasibility,
        b.dual_infeasibility
    );
    if let Some(p) = &r.passed_over {
        say!(
            "  passed over: {:.6} (start {}), {} ({:.1} ms)",
            p.objective,
            p.start,
            p.resolution.summary(),
            1e3 * p.resolution.seconds
        );
    }
    if let Some(c) = &r.resolution {
        say!("  {} ({:.1} ms)", c.summary(), 1e3 * c.seconds);
    }
    for w in &r.warnings {
        say!("  warning: {w}");
    }
}

fn plot_strike(path: &Path, r: &StrikeResult) -> Result<(), CliError> {
    let b = &r.best;
    let series =
        |cols: std::ops::Range<usize>, rows: &[Vec<f64>], names: &[String]| -> Vec<Series> {
            cols.map(|i| Series {
                name: names[i].clone(),
                x: b.t.clone(),
                y: rows.iter().map(|q| q[i]).collect(),
            })
            .collect()
        };
    let charts = vec![
        Chart {
            title: "Centre of mass".into(),
            x_label: "t (s)".into(),
            y_label: "position (cm)".into(),
            series: series(0..3, &b.q, &b.coordinates),
            ..Default::default()
        },
        Chart {
            title: "Euler angles".into(),
            x_label: "t (s)".into(),
            y_label: "angle (rad)".into(),
            series: series(3..6, &b.q, &b.coordinates),
            ..Default::default()
        },
        Chart {
            title: "Body forces".into(),
            x_label: "t (s)".into(),
            y_label: "force (g cm/s²)".into(),
            series: series(0..3, &b.u, &b.controls),
            ..Default::default()
        },
        Chart {
            title: "Body torques".into(),
            x_label: "t (s)".into(),
            y_label: "torque (g cm²/s²)".into(),
            series: series(3..6, &b.u, &b.controls),
            ..Default::default()
        },
    ];
    write_svg(path, &charts, 2)?;
    Ok(())
}
