//! `dmoc fish validate`: the discretization checks of spec §6 (paper §2.2.2)
//! across a sequence of node counts, with the observed orders of convergence
//! (fitted over every grid, and on the finest grids alone).
//!
//! The instance is solved once at its own N (default multistart) and every
//! other N starts from that optimum resampled — continuation in N keeps all
//! of them on the same branch, so the table compares like with like.

use std::fmt::Write as _;

use dmoc::plot::{Axis, Chart, Series, write_svg};
use dmoc::problems::fish::solve::{self, Starts, TrajectoryGuess};
use dmoc::problems::fish::validation::{
    Kirchhoff, finest_order, fitted_order, forward_discrepancy, inverse_discrepancy,
    three_grid_order,
};
use dmoc::sqp::{Settings, Status};
use dmoc::transcription::MAX_NODES;

use super::common::{CliError, write_file};
use super::fish::{ValidateArgs, check_reachable, load};

struct Row {
    n: usize,
    h: f64,
    status: Status,
    cost: f64,
    iterations: usize,
    position: f64,
    angle: f64,
    attitude: f64,
    interior: f64,
    ends: f64,
}

fn to6(rows: &[Vec<f64>]) -> Vec<[f64; 6]> {
    rows.iter().map(|r| std::array::from_fn(|i| r[i])).collect()
}

/// Runs `dmoc fish validate`.
pub fn run(a: ValidateArgs) -> Result<i32, CliError> {
    let inst = load(a.instance.as_deref())?;
    for w in &inst.notes {
        say!("warning: {w}");
    }
    if a.nodes.iter().any(|&n| n < 4) {
        return Err(CliError(
            "--nodes: the inverse check needs at least 4 nodes".into(),
        ));
    }
    if let Some(n) = a.nodes.iter().find(|&&n| n > MAX_NODES) {
        return Err(CliError(format!(
            "--nodes: at most {MAX_NODES} nodes, got {n}"
        )));
    }
    check_reachable(&inst, a.instance.as_deref())?;
    let settings = Settings::default();
    let reference = solve::solve(
        &inst,
        &Starts::Multistart(solve::default_starts(&inst)),
        &settings,
    )?;
    if reference.best.status != Status::Optimal {
        return Err(CliError(format!(
            "the instance itself (N = {}) did not solve: {}",
            inst.spec.nodes, reference.best.message
        )));
    }
    let branch = TrajectoryGuess::of(&reference.best);
    let k = Kirchhoff::from_body(&inst.body);
    let q_start: [f64; 6] = std::array::from_fn(|i| inst.spec.start_q[i]);
    let qdot_start: [f64; 6] = std::array::from_fn(|i| inst.spec.start_qdot[i]);
    let mut rows = Vec::new();
    for &n in &a.nodes {
        let r = solve::solve(
            &inst.with_nodes(n),
            &Starts::Trajectory(branch.clone()),
            &settings,
        )?;
        let b = &r.best;
        let (u, q) = (to6(&b.u), to6(&b.q));
        let fwd = forward_discrepancy(&k, &q_start, &qdot_start, b.h, &u, &q)?;
        let inv = inverse_discrepancy(&k, b.h, &q, &u)?;
        rows.push(Row {
            n,
            h: b.h,
            status: b.status,
            cost: b.cost,
            iterations: b.iterations,
            position: fwd.max_position,
            angle: fwd.max_angle,
            attitude: fwd.max_attitude,
            interior: inv.interior,
            ends: inv.ends,
        });
    }
    let mut csv = String::from(
        "N,h,status,cost,iterations,forward_position_cm,forward_angle_rad,inverse_interior,inverse_ends,forward_attitude_rad\n",
    );
    say!(
        "{:>4} {:>10} {:>9} {:>14} {:>5} {:>12} {:>12} {:>12} {:>12} {:>12}",
        "N",
        "h (s)",
        "status",
        "cost C_d",
        "iter",
        "fwd pos (cm)",
        "fwd ang",
        "fwd attitude",
        "inv interior",
        "inv ends"
    );
    for r in &rows {
        say!(
            "{:>4} {:>10.6} {:>9} {:>14.6} {:>5} {:>12.3e} {:>12.3e} {:>12.3e} {:>12.3e} {:>12.3e}",
            r.n,
            r.h,
            if r.status == Status::Optimal {
                "optimal"
            } else {
                r.status.as_str()
            },
            r.cost,
            r.iterations,
            r.position,
            r.angle,
            r.attitude,
            r.interior,
            r.ends
        );
        writeln!(
            csv,
            "{},{:.17e},{},{:.17e},{},{:.17e},{:.17e},{:.17e},{:.17e},{:.17e}",
            r.n,
            r.h,
            r.status,
            r.cost,
            r.iterations,
            r.position,
            r.angle,
            r.interior,
            r.ends,
            r.attitude
        )
        .expect("string");
    }
    let h: Vec<f64> = rows.iter().map(|r| r.h).collect();
    let col = |f: &dyn Fn(&Row) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    // The cost's error against the finest grid, over the others.
    let finest = rows
        .iter()
        .min_by(|a, b| a.h.total_cmp(&b.h))
        .map(|r| r.cost)
        .unwrap_or(f64::NAN);
    let (hc, cost_err): (Vec<f64>, Vec<f64>) = rows
        .iter()
        .filter(|r| r.cost != finest)
        .map(|r| (r.h, (r.cost - finest).abs()))
        .unzip();
    let shown = |o: Option<f64>| o.map(|o| format!("{o:.2}")).unwrap_or("—".into());
    let order = |hs: &[f64], e: &[f64]| shown(fitted_order(hs, e));
    say!(
        "fitted order in h: forward position {}, forward angle {}, forward attitude {}, inverse interior {}, inverse ends {}, cost (vs finest) {}",
        order(&h, &col(&|r| r.position)),
        order(&h, &col(&|r| r.angle)),
        order(&h, &col(&|r| r.attitude)),
        order(&h, &col(&|r| r.interior)),
        order(&h, &col(&|r| r.ends)),
        order(&hc, &cost_err),
    );
    say!(
        "order on the finest grids: forward position {}, forward angle {}, forward attitude {}, inverse interior {}, inverse ends {}, cost (three finest) {}",
        shown(finest_order(&h, &col(&|r| r.position))),
        shown(finest_order(&h, &col(&|r| r.angle))),
        shown(finest_order(&h, &col(&|r| r.attitude))),
        shown(finest_order(&h, &col(&|r| r.interior))),
        shown(finest_order(&h, &col(&|r| r.ends))),
        shown(three_grid_order(&h, &col(&|r| r.cost))),
    );
    write_file(&a.csv, &csv)?;
    let series = |name: &str, x: &[f64], y: Vec<f64>| Series {
        name: name.into(),
        x: x.to_vec(),
        y,
    };
    let charts = vec![
        Chart {
            title: "Forward check: RK45 from the optimal controls".into(),
            x_label: "h (s)".into(),
            y_label: "largest discrepancy".into(),
            x_axis: Axis::Log,
            y_axis: Axis::Log,
            series: vec![
                series("position (cm)", &h, col(&|r| r.position)),
                series("Euler angles (rad)", &h, col(&|r| r.angle)),
                series("attitude (rad)", &h, col(&|r| r.attitude)),
            ],
        },
        Chart {
            title: "Inverse check: controls from the trajectory".into(),
            x_label: "h (s)".into(),
            y_label: "largest relative difference".into(),
            x_axis: Axis::Log,
            y_axis: Axis::Log,
            series: vec![
                series("interior nodes", &h, col(&|r| r.interior)),
                series("end nodes", &h, col(&|r| r.ends)),
            ],
        },
        Chart {
            title: "Cost against the finest grid".into(),
            x_label: "h (s)".into(),
            y_label: "|C_d(h) − C_d(h_min)|".into(),
            x_axis: Axis::Log,
            y_axis: Axis::Log,
            series: vec![series("cost", &hc, cost_err.clone())],
        },
    ];
    write_svg(&a.plot, &charts, 3)?;
    say!(
        "table written to {}, plot to {}",
        a.csv.display(),
        a.plot.display()
    );
    Ok(if rows.iter().all(|r| r.status == Status::Optimal) {
        0
    } else {
        1
    })
}
