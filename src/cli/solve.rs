//! `dmoc solve`: an optimal control problem of any problem file.

use std::path::PathBuf;

use dmoc::basin_hopping::{self, Hopping};
use dmoc::multistart::MAX_STARTS;
use dmoc::ocp::{self, OcpError, OcpResult, StartPoint};
use dmoc::resolution::{self, PassedOver, ResolutionCheck};
use dmoc::sqp::Status;
use dmoc::transcription::{Dmoc, Guess, MAX_NODES, Units, characteristic_units};
use dmoc::{continuation, multistart};

use super::common::{
    CliError, find, load_instance, parse_param, round_line, start_line, write_file,
};

/// The initial guess shapes.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum GuessArg {
    /// Linear in the coordinates between start and end.
    Linear,
    /// Quadratic, consistent with the start velocity.
    Quadratic,
}

/// Arguments of `dmoc solve`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The problem file, e.g. `pendulum`.
    problem: String,
    /// The instance (default: the problem's own default instance).
    instance: Option<PathBuf>,
    /// Number of nodes N.
    #[arg(long)]
    nodes: Option<usize>,
    /// Duration (s).
    #[arg(long)]
    duration: Option<f64>,
    /// Parameter values, `name=value` (repeatable; after the instance's).
    #[arg(long = "param", value_parser = parse_param)]
    params: Vec<(String, f64)>,
    /// Initial guess (default: the instance's, else linear).
    #[arg(long, value_enum)]
    guess: Option<GuessArg>,
    /// Number of starts, solved in parallel, the best optimum kept: the
    /// guess, the other shape, then seeded random perturbations of the
    /// straight line (random-1, …; up to one unit — rad or m, or the
    /// coordinate's unit the problem is solved in — per coordinate).
    /// Default 1: a single solve from the guess.
    #[arg(long, default_value_t = 1)]
    multistart: usize,
    /// Basin hopping after a multistart: rounds of this many seeded smooth
    /// perturbations (up to 0.2 units per coordinate) of the best optimum
    /// so far, the centre moved to a cheaper one, until two rounds in a row
    /// find nothing cheaper (at most 6). Default 0: none.
    #[arg(long, default_value_t = 0)]
    hops: usize,
    /// Continuation in N: solve the starts on a grid of this many nodes,
    /// then refine the best three distinct optima (and the cheapest resolved
    /// one if those all look under-resolved) on grids twice as fine at
    /// a time up to N, each from the optimum of the grid before (trajectory
    /// and multipliers, at most 50 iterations). At least 3, below N.
    #[arg(long)]
    coarse_nodes: Option<usize>,
    /// Skip the resolution check: by default the optimum is refined once on
    /// 2N − 1 nodes (25 iterations, from its trajectory and multipliers,
    /// and up to 100 more while its objective stays within 2 %) and called
    /// under-resolved, with a warning, when its objective moves by more
    /// than 2 % or the refinement does not converge.
    #[arg(long)]
    no_resolution_check: bool,
    /// When the cheapest optimum of a multistart is under-resolved, check
    /// the next three cheapest distinct ones and report the first resolved
    /// one (the one passed over goes to `passed_over` in the JSON, with a
    /// warning).
    #[arg(long, conflicts_with = "no_resolution_check")]
    prefer_resolved: bool,
    /// Write the result as JSON.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write the trajectory as CSV.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Solve the problem in the units it is stated in. By default an
    /// instance without `[units]` whose duration, travel, energy, forces or
    /// cost lie outside 1/16–16 is solved in characteristic units, powers of
    /// two in which it is of ordinary size
    /// (`dmoc::transcription::characteristic_units`); figures are reported
    /// in the instance's own units either way.
    #[arg(long)]
    stated_units: bool,
    /// Print the solver's iteration log.
    #[arg(long)]
    verbose: bool,
}

/// Runs `dmoc solve`.
pub fn run(a: Args) -> Result<i32, CliError> {
    let entry = find(&a.problem)?;
    let mut inst = load_instance(entry, a.instance.as_deref())?;
    inst.params.extend(a.params.iter().cloned());
    if let Some(n) = a.nodes {
        if !(2..=MAX_NODES).contains(&n) {
            return Err(CliError(format!(
                "--nodes must be at least 2 and at most {MAX_NODES}, got {n}"
            )));
        }
        inst.spec.nodes = n;
    }
    if let Some(t) = a.duration {
        if !(t.is_finite() && t > 0.0) {
            return Err(CliError(format!("--duration must be positive, got {t}")));
        }
        inst.spec.duration = t;
    }
    if a.verbose {
        inst.settings.verbose = true;
    }
    let guess = match a.guess {
        Some(GuessArg::Linear) => Guess::Linear,
        Some(GuessArg::Quadratic) => Guess::Quadratic,
        None => inst.guess,
    };
    if a.multistart == 0 {
        return Err(CliError("--multistart needs at least 1 start".into()));
    }
    if a.multistart > MAX_STARTS {
        return Err(CliError(format!(
            "--multistart takes at most {MAX_STARTS} starts"
        )));
    }
    if let Some(n0) = a.coarse_nodes
        && !(3..inst.spec.nodes).contains(&n0)
    {
        return Err(CliError(format!(
            "--coarse-nodes must be at least 3 and below the {} nodes of the problem, got {n0}",
            inst.spec.nodes
        )));
    }
    let sys = entry.build(&inst.params)?;
    let units_from = match &inst.spec.units {
        Some(_) => Some(UnitsFrom::Instance),
        None if a.stated_units => None,
        None => {
            inst.spec.units = characteristic_units(sys.as_ref(), &inst.spec);
            inst.spec.units.as_ref().map(|_| UnitsFrom::Characteristic)
        }
    };
    let mut warnings = inst.notes.clone();
    let Outcome {
        best: mut result,
        alternatives,
    } = match a.coarse_nodes {
        Some(n0) => {
            let (r, w) = continued(sys.as_ref(), &inst, guess, a.multistart, a.hops, n0)?;
            warnings.extend(w);
            r
        }
        None if a.multistart == 1 && a.hops == 0 => Outcome {
            best: Picked {
                start: guess_name(guess).to_string(),
                result: ocp::solve(
                    sys.as_ref(),
                    &inst.spec,
                    &inst.settings,
                    &StartPoint::Guess(guess),
                )?,
            },
            alternatives: Vec::new(),
        },
        None => best_of_starts(sys.as_ref(), &inst, guess, a.multistart, a.hops)?,
    };
    let mut check = if a.no_resolution_check
        || result.result.status != Status::Optimal
        || resolution::fine_nodes(inst.spec.nodes).is_none()
    {
        None
    } else {
        // A check that cannot run costs the solve nothing but a warning.
        resolution::check(
            sys.as_ref(),
            &inst.spec,
            &inst.settings,
            &result.result,
            refinement,
        )
        .map_err(|e| warnings.push(format!("the resolution check could not run: {e}")))
        .ok()
    };
    let mut passed_over = None;
    if a.prefer_resolved
        && let Some(failed) = check.as_ref().filter(|c| !c.resolved)
    {
        let candidates: Vec<&OcpResult> = alternatives.iter().map(|p| &p.result).collect();
        match resolution::first_resolved(
            sys.as_ref(),
            &inst.spec,
            &inst.settings,
            &candidates,
            refinement,
        ) {
            Ok(Some((k, resolved))) => {
                let cheaper = std::mem::replace(&mut result, alternatives[k].clone());
                let p = PassedOver {
                    start: cheaper.start,
                    objective: cheaper.result.objective,
                    cost: cheaper.result.cost,
                    resolution: failed.clone(),
                };
                warnings.push(p.warning(result.result.objective));
                passed_over = Some(p);
                check = Some(resolved);
            }
            Ok(None) => warnings.push(resolution::none_resolved_warning(alternatives.len())),
            Err(e) => warnings.push(format!(
                "the search for a resolved optimum could not run: {e}"
            )),
        }
    }
    let result = result.result;
    // The trajectory's signs of under-resolution, unless the check found
    // the optimum resolved (the measurement supersedes them); then the
    // check's own warning.
    if !check.as_ref().is_some_and(|c| c.resolved) {
        warnings.extend(ocp::resolution_warnings(&result));
    }
    warnings.extend(check.as_ref().and_then(ResolutionCheck::warning));
    say!(
        "{}: {} after {} iterations in {:.4} s; objective {:.10e}; primal infeasibility {:.2e}, KKT error {:.2e}",
        a.problem,
        result.status,
        result.iterations,
        result.solve_seconds,
        result.objective,
        result.primal_infeasibility,
        result.kkt_error
    );
    if result.status != Status::Optimal {
        say!("  {}", result.message);
    }
    match (&units_from, &inst.spec.units) {
        (Some(UnitsFrom::Instance), _) => {
            say!("  solved in the units of the instance's [units]; every figure in its own units")
        }
        (Some(UnitsFrom::Characteristic), Some(u)) => say!(
            "  solved in characteristic units ({}); every figure in the instance's own units",
            unit_list(u, sys.info())
        ),
        _ => {}
    }
    if let Some(c) = &check {
        say!("  {} ({:.1} ms)", c.summary(), 1e3 * c.seconds);
    }
    for w in &warnings {
        say!("  warning: {w}");
    }
    if let Some(p) = &a.out {
        let out = Output {
            result: &result,
            units: inst.spec.units.as_ref(),
            units_from,
            warnings: &warnings,
            resolution: check.as_ref(),
            passed_over: passed_over.as_ref(),
        };
        let text = serde_json::to_string_pretty(&out).map_err(|e| CliError(e.to_string()))?;
        write_file(p, &text)?;
    }
    if let Some(p) = &a.csv {
        let mut buf = Vec::new();
        result
            .write_csv(&mut buf)
            .map_err(|e| CliError(e.to_string()))?;
        write_file(p, &String::from_utf8_lossy(&buf))?;
    }
    Ok(if result.status == Status::Optimal {
        0
    } else {
        1
    })
}

/// The JSON result of `dmoc solve`: the solve's record and the warnings about it.
#[derive(serde::Serialize)]
struct Output<'a> {
    #[serde(flatten)]
    result: &'a OcpResult,
    /// The units the solver worked in (`None`: the numbers as stated).
    units: Option<&'a Units>,
    /// Where they came from.
    units_from: Option<UnitsFrom>,
    /// Under-resolution (see [`ocp::resolution_warnings`] and
    /// [`resolution::check`]) and continuation warnings.
    warnings: &'a [String],
    /// The resolution check, if it ran.
    resolution: Option<&'a ResolutionCheck>,
    /// The cheaper, under-resolved optimum `--prefer-resolved` passed over.
    passed_over: Option<&'a PassedOver>,
}

/// Where the units a problem was solved in came from.
#[derive(Clone, Copy, Debug, serde::Serialize)]
#[serde(rename_all = "snake_case")]
enum UnitsFrom {
    /// The instance's `[units]`.
    Instance,
    /// [`characteristic_units`].
    Characteristic,
}

/// The units other than `1`, by name, e.g. `time 2^-9, energy 2^18, force 2^18`.
fn unit_list(u: &Units, info: &dmoc::system::SystemInfo) -> String {
    let named = |names: &[&str], v: &[f64]| -> Vec<(String, f64)> {
        names
            .iter()
            .map(|n| n.to_string())
            .zip(v.iter().copied())
            .collect()
    };
    let constraint = |what: &str, v: &[f64]| -> Vec<(String, f64)> {
        (0..v.len())
            .map(|i| format!("{what} {i}"))
            .zip(v.iter().copied())
            .collect()
    };
    [
        ("time".to_string(), u.time),
        ("energy".to_string(), u.energy),
        ("objective".to_string(), u.objective),
    ]
    .into_iter()
    .chain(named(info.coords, &u.coordinates))
    .chain(named(info.controls, &u.controls))
    .chain(u.outputs.iter().cloned())
    .chain(constraint("node constraint", &u.node_constraints))
    .chain(constraint("midpoint constraint", &u.midpoint_constraints))
    .filter(|(_, v)| *v != 1.0)
    .map(|(name, v)| match v.log2() {
        e if e == e.round() => format!("{name} 2^{e}"),
        _ => format!("{name} {v}"),
    })
    .collect::<Vec<_>>()
    .join(", ")
}

/// The start of a resolution check's refinement: the optimum resampled,
/// its multipliers carried ([`continuation::refinement_start`]).
fn refinement(
    fine: &Dmoc<'_>,
    layout: &dmoc::transcription::Layout,
    name: &str,
    r: &OcpResult,
) -> Result<multistart::NamedStart, OcpError> {
    Ok(continuation::refinement_start(fine, layout, name, r))
}

/// A result and the start that reached it.
#[derive(Clone)]
struct Picked {
    start: String,
    result: OcpResult,
}

/// What a solve reports: its best result, and the next-cheapest distinct
/// optima for `--prefer-resolved`.
struct Outcome {
    best: Picked,
    alternatives: Vec<Picked>,
}

/// The start name of a single solve from `guess`.
fn guess_name(guess: Guess) -> &'static str {
    match guess {
        Guess::Linear => "linear",
        Guess::Quadratic => "quadratic",
    }
}

/// The multistart of `dmoc solve`: its best optimum (else its least
/// infeasible result), after a line per start.
fn best_of_starts(
    sys: &dyn dmoc::system::System,
    inst: &dmoc::instance::Instance,
    guess: Guess,
    k: usize,
    hops: usize,
) -> Result<Outcome, CliError> {
    let nlp = Dmoc::new(sys, inst.spec.clone()).map_err(|e| CliError(e.to_string()))?;
    let starts = multistart::generic_starts(&nlp, guess, k);
    let mut ms = multistart::solve(sys, &inst.spec, &inst.settings, &starts)?;
    let rounds;
    (ms, rounds) = basin_hopping::improve(
        sys,
        &inst.spec,
        &inst.settings,
        ms,
        &hopping(hops, &inst.spec),
    )?;
    for run in &ms.runs[..k] {
        say!("{}", start_line(run));
    }
    for (i, h) in rounds.iter().enumerate() {
        say!("{}", round_line(i, "", h));
    }
    let runs = ms.runs.len();
    say!(
        "best of {k} starts{}: reached by {} of {runs} ({:.1} ms in all)",
        if runs > k {
            format!(" and {} hops", runs - k)
        } else {
            String::new()
        },
        ms.reached_best(),
        1e3 * ms.seconds
    );
    pick(ms, runs)
}

/// `hops` hops a round of [`HOP_AMPLITUDE`] on every coordinate, in the
/// coordinate units the spec is solved in ([`multistart::coordinate_units`]).
fn hopping(hops: usize, spec: &dmoc::transcription::Spec) -> Hopping {
    let units = multistart::coordinate_units(spec);
    Hopping {
        hops,
        ..Hopping::around(vec![HOP_AMPLITUDE; units.len()], units)
    }
}

/// The largest perturbation of a `dmoc solve` basin hop per coordinate, in
/// its own unit (rad or m): a fifth of [`multistart::GENERIC_AMPLITUDE`], the
/// fish's ratio of hop to random-start amplitudes.
const HOP_AMPLITUDE: f64 = 0.2 * multistart::GENERIC_AMPLITUDE;

/// The continuation of `dmoc solve --coarse-nodes`: the generic starts on
/// the coarse grid, their best distinct optima refined up to N, a block of
/// lines per grid; the best refined optimum and the continuation's warnings.
fn continued(
    sys: &dyn dmoc::system::System,
    inst: &dmoc::instance::Instance,
    guess: Guess,
    k: usize,
    hops: usize,
    coarse_nodes: usize,
) -> Result<(Outcome, Vec<String>), CliError> {
    let c = continuation::solve_with(
        sys,
        &inst.spec,
        &inst.settings,
        coarse_nodes,
        |nlp| Ok::<_, OcpError>(multistart::generic_starts(nlp, guess, k)),
        |fine, layout, name, coarse| Ok(continuation::refinement_start(fine, layout, name, coarse)),
        (hops > 0).then(|| hopping(hops, &inst.spec)).as_ref(),
    )?;
    let what = |l: &continuation::Level| if l.refined { "refinements" } else { "starts" };
    for (l, level) in c.levels.iter().enumerate() {
        say!("N = {}: {} {}", level.nodes, level.runs.len(), what(level));
        for run in &level.runs {
            say!("{}", start_line(run));
        }
        if l == 0 {
            for (i, h) in c.hop_rounds.iter().enumerate() {
                say!("{}", round_line(i, "", h));
            }
        }
    }
    say!(
        "best of {} {} at N = {}: reached by {} ({:.1} ms in all)",
        c.last.runs.len(),
        c.levels.last().map_or("starts", what),
        inst.spec.nodes,
        c.last.reached_best(),
        1e3 * c.seconds
    );
    let n = c.last.runs.len();
    Ok((pick(c.last, n)?, c.warnings))
}

/// The best optimum of a multistart (else its least infeasible result) and
/// the next-cheapest distinct optima after it, at most
/// [`resolution::CANDIDATES`], cheapest first.
fn pick(mut ms: multistart::Multistart, k: usize) -> Result<Outcome, CliError> {
    let pick = ms.best.or_else(|| {
        (0..ms.results.len())
            .filter(|&i| ms.results[i].is_some())
            .min_by(|&i, &j| {
                let p = |i: usize| {
                    ms.results[i]
                        .as_ref()
                        .map_or(f64::INFINITY, |r| r.primal_infeasibility)
                };
                p(i).total_cmp(&p(j))
            })
    });
    let Some(i) = pick else {
        return Err(CliError(format!("none of the {k} starts could be solved")));
    };
    let objective = |j: usize| ms.runs[j].objective;
    let alternatives: Vec<usize> = ms
        .distinct_optima(resolution::CANDIDATES + 1)
        .into_iter()
        .filter(|&j| !multistart::same_optimum(objective(j), objective(i)))
        .take(resolution::CANDIDATES)
        .collect();
    let mut take = |j: usize| {
        Some(Picked {
            start: ms.runs[j].name.clone(),
            result: ms.results[j].take()?,
        })
    };
    let best = take(i).expect("picked a start with a result");
    Ok(Outcome {
        best,
        alternatives: alternatives.into_iter().filter_map(&mut take).collect(),
    })
}
