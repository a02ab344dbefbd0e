//! `dmoc simulate`: the variational integrator from an initial state, with zero controls.

use std::fmt::Write as _;
use std::path::PathBuf;

use dmoc::integrator::{NewtonSettings, simulate};
use dmoc::lagrangian::energy;

use super::common::{CliError, find, load_instance, parse_param, write_file};

/// Arguments of `dmoc simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The problem file, e.g. `pendulum`.
    problem: String,
    /// An instance whose `[start]` and `[params]` are used (default: the problem's own).
    instance: Option<PathBuf>,
    /// Number of steps.
    #[arg(long, default_value_t = 1000)]
    steps: usize,
    /// Step size.
    #[arg(long, default_value_t = 0.01)]
    dt: f64,
    /// Initial configuration, comma-separated in coordinate order (default: the instance's start).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    q0: Option<Vec<f64>>,
    /// Initial velocity, comma-separated (default: the instance's start).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    qdot0: Option<Vec<f64>>,
    /// Parameter values, `name=value` (repeatable).
    #[arg(long = "param", value_parser = parse_param)]
    params: Vec<(String, f64)>,
    /// Write the trajectory as CSV (t, q, q̇, energy).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs `dmoc simulate`.
pub fn run(a: Args) -> Result<i32, CliError> {
    let entry = find(&a.problem)?;
    let inst = load_instance(entry, a.instance.as_deref())?;
    let mut params = inst.params.clone();
    params.extend(a.params.iter().cloned());
    let sys = entry.build(&params)?;
    let info = sys.info();
    let q0 = a.q0.unwrap_or(inst.spec.start_q.clone());
    let v0 = a.qdot0.unwrap_or(inst.spec.start_qdot.clone());
    let traj = simulate(
        sys.as_ref(),
        &q0,
        &v0,
        a.dt,
        a.steps,
        &[],
        NewtonSettings::default(),
    )?;
    let e0 = energy(sys.as_ref(), &traj.q[0], &traj.qdot[0]);
    let mut max_de = 0.0f64;
    let mut csv = String::new();
    let header: Vec<String> = std::iter::once("t".to_string())
        .chain(info.coords.iter().map(|c| c.to_string()))
        .chain(info.coords.iter().map(|c| format!("{c}_dot")))
        .chain(std::iter::once("energy".to_string()))
        .collect();
    writeln!(csv, "{}", header.join(",")).expect("string");
    for k in 0..traj.t.len() {
        let e = energy(sys.as_ref(), &traj.q[k], &traj.qdot[k]);
        max_de = max_de.max((e - e0).abs());
        let row: Vec<String> = std::iter::once(traj.t[k])
            .chain(traj.q[k].iter().copied())
            .chain(traj.qdot[k].iter().copied())
            .chain(std::iter::once(e))
            .map(|v| format!("{v:.15e}"))
            .collect();
        writeln!(csv, "{}", row.join(",")).expect("string");
    }
    say!(
        "{}: {} steps of {} s to t = {:.6}; energy {:.10e}, largest deviation {:.3e}",
        a.problem,
        a.steps,
        a.dt,
        traj.t.last().copied().unwrap_or(0.0),
        e0,
        max_de
    );
    if let Some(p) = &a.out {
        write_file(p, &csv)?;
        say!("trajectory written to {}", p.display());
    }
    Ok(0)
}
