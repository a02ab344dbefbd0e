//! The characteristic units of a spec that states none: powers of two in
//! which a problem far from ordinary size (a cart-pole in kilometres, a
//! swing-up in milliseconds) becomes a problem of ordinary size.
//!
//! The SQP's tolerances and safeguards are absolute numbers, tuned on
//! problems whose durations, masses, lengths and forces are of order one.
//! A cart-pole whose lengths are a thousandth of Kelly's, or whose swing-up
//! takes 2 ms, is the same problem in other units, but stated as it is the
//! solver ends at the iteration limit or with a numerical error
//! (BENCHMARKS.md, "Characteristic units of any problem file"). The rule
//! here measures the problem at its start and picks, one after the other:
//!
//! - time `τ`: the duration `T` (the guess's, if free);
//! - coordinate `i`, `D_i`: the largest of `|q_I,i|`, `|q_F,i|`,
//!   `|q_F,i − q_I,i|` and `T |q̇_i|` at either end — how far it travels;
//! - energy `E`: `max_i M_ii D_i² / τ²` with `M = ∂²L/∂q̇²` at the start —
//!   the kinetic energy of moving a coordinate by its unit in the time unit;
//! - control `j`, `U_j`: `E / max_i |∂Q_i/∂u_j| D_i` at the start with
//!   `u = 0` — the control whose generalized force does that work;
//! - the objective: `T` times the largest change of the node or midpoint
//!   cost when one of its arguments moves by its unit (to second order,
//!   [`unit_change`]), or `w_T T` of a free horizon if larger;
//! - a prescribed output, a node or a midpoint constraint: the largest change
//!   of its rows when one argument moves by its unit.
//!
//! Each measure becomes the power of two nearest it, or `1` when it lies
//! within the factor [`ORDINARY`] of one (`1/16 < x < 16`). When every
//! unit is `1` the rule gives `None` and the problem is solved as stated,
//! bit for bit as before the rule: so is every problem file of `dmoc solve`
//! in its default instance (a test says so). With units that are powers of two the program in them is the
//! stated one scaled exactly, so only the solver's absolute numbers
//! (tolerances, regularizations, safeguards) see a difference.
//!
//! Not here: how units enter the transcription ([`super::units`],
//! [`crate::in_units`]), and the fish's own rule, which follows its physics
//! (`dmoc_problems::fish::units`).

use super::units::power_of_two_beyond;
use super::{Spec, Units};
use crate::jet::{Order, ScalarJet, VectorJet};
use crate::system::System;

/// The factor within which a measure is ordinary: one between `1/16` and
/// `16` gives the unit `1`.
pub const ORDINARY: f64 = 16.0;

/// The characteristic units of `spec` (the rule of the module header), or
/// `None` when every one is `1` or the spec's vectors do not fit the problem
/// (its validation then says why).
pub fn characteristic_units(sys: &dyn System, spec: &Spec) -> Option<Units> {
    let info = sys.info();
    let (n, m) = (info.nq(), info.nu());
    if spec.start_q.len() != n
        || spec.start_qdot.len() != n
        || spec.end_q.len() != n
        || spec.end_qdot.len() != n
    {
        return None;
    }
    let t = spec.duration;
    let time = snap(t);
    let coordinates: Vec<f64> = (0..n)
        .map(|i| {
            let (a, v) = (spec.start_q[i], spec.start_qdot[i]);
            let mut s = a.abs().max(t * v.abs());
            if let Some(b) = spec.end_q[i] {
                s = s.max(b.abs()).max((b - a).abs());
            }
            if let Some(w) = spec.end_qdot[i] {
                s = s.max(t * w.abs());
            }
            snap(s)
        })
        .collect();
    let d = &coordinates;

    // E from the mass matrix ∂²L/∂q̇² at (q_I, q̇_I).
    let y: Vec<f64> = spec
        .start_q
        .iter()
        .chain(&spec.start_qdot)
        .copied()
        .collect();
    let mut lag = ScalarJet::new(2 * n);
    sys.lagrangian_jet(&y, Order::Hessian, None, &mut lag);
    let energy = snap(
        (0..n)
            .map(|i| lag.hess[(n + i) * 2 * n + n + i].abs() * d[i] * d[i] / (time * time))
            .fold(0.0, f64::max),
    );

    // U_j from the input columns ∂Q/∂u_j at (q_I, 0).
    let x: Vec<f64> = spec
        .start_q
        .iter()
        .copied()
        .chain(std::iter::repeat_n(0.0, m))
        .collect();
    let mut forces = VectorJet::new(n, n + m);
    sys.forces_jet(&x, Order::Gradient, &mut forces);
    let controls: Vec<f64> = (0..m)
        .map(|j| {
            let reach = (0..n)
                .map(|i| forces.jac(i, n + j).abs() * d[i])
                .fold(0.0, f64::max);
            if reach > 0.0 {
                snap(energy / reach)
            } else {
                1.0
            }
        })
        .collect();

    // The units of the local vectors: (q, u) at a node, (q̄, q̇̄) at a midpoint.
    let node_units: Vec<f64> = d.iter().chain(&controls).copied().collect();
    let mid_units: Vec<f64> = d
        .iter()
        .copied()
        .chain(d.iter().map(|d| d / time))
        .collect();

    let mut cost = 0.0_f64;
    if info.has_node_cost {
        let mut j = ScalarJet::new(n + m);
        sys.node_cost_jet(&x, Order::Hessian, &mut j);
        cost = cost.max(scalar_change(&j, &node_units));
    }
    if info.has_midpoint_cost {
        let mut j = ScalarJet::new(2 * n);
        sys.midpoint_cost_jet(&y, Order::Hessian, &mut j);
        cost = cost.max(scalar_change(&j, &mid_units));
    }
    let mut objective = t * cost;
    if let Some(f) = &spec.free_time {
        objective = objective.max(f.weight.abs() * t);
    }
    let objective = snap(objective);

    let outputs: Vec<(String, f64)> = spec
        .end_outputs
        .iter()
        .filter_map(|(name, _)| {
            let o = info.outputs.iter().position(|o| o.name == *name)?;
            let mut j = VectorJet::new(info.outputs[o].dim, n);
            sys.output_jet(o, &spec.start_q, Order::Hessian, &mut j);
            let unit = snap(vector_change(&j, d).into_iter().fold(0.0, f64::max));
            (unit != 1.0).then(|| (name.clone(), unit))
        })
        .collect();

    let node_constraints = if info.node_constraints.is_empty() {
        Vec::new()
    } else {
        let mut j = VectorJet::new(info.node_constraints.len(), n + m);
        sys.node_constraints_jet(&x, Order::Hessian, &mut j);
        vector_change(&j, &node_units)
            .into_iter()
            .map(snap)
            .collect()
    };
    let midpoint_constraints = if info.midpoint_constraints.is_empty() {
        Vec::new()
    } else {
        let mut j = VectorJet::new(info.midpoint_constraints.len(), 2 * n);
        sys.midpoint_constraints_jet(&y, Order::Hessian, &mut j);
        vector_change(&j, &mid_units)
            .into_iter()
            .map(snap)
            .collect()
    };

    let units = Units {
        time,
        coordinates,
        controls,
        energy,
        objective,
        outputs,
        node_constraints,
        midpoint_constraints,
    };
    let stated = units.named().all(|(_, u)| u == 1.0);
    (!stated).then_some(units)
}

/// The change of a function with gradient `g` and Hessian diagonal `h_jj`
/// when argument `j` alone moves by `unit`, to second order, bounded by the
/// sum of the magnitudes: `|g_j| unit + ½ |h_jj| unit²`.
pub fn unit_change(g: f64, h_jj: f64, unit: f64) -> f64 {
    g.abs() * unit + 0.5 * h_jj.abs() * unit * unit
}

/// The largest [`unit_change`] of a scalar jet over its arguments.
fn scalar_change(j: &ScalarJet, units: &[f64]) -> f64 {
    let k = units.len();
    (0..k)
        .map(|a| unit_change(j.grad[a], j.hess[a * k + a], units[a]))
        .fold(0.0, f64::max)
}

/// The largest [`unit_change`] of each row of a vector jet over its arguments.
fn vector_change(j: &VectorJet, units: &[f64]) -> Vec<f64> {
    (0..j.outputs())
        .map(|r| {
            (0..units.len())
                .map(|a| unit_change(j.jac(r, a), j.hess(r, a, a), units[a]))
                .fold(0.0, f64::max)
        })
        .collect()
}

/// The unit a measure `x` gives: the power of two nearest it, or `1` within
/// the factor [`ORDINARY`] of one or when `x` is zero, infinite or NaN (no
/// evidence of a scale).
fn snap(x: f64) -> f64 {
    power_of_two_beyond(x, ORDINARY)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_measure_snaps_to_the_nearest_power_of_two_outside_the_ordinary_range() {
        assert_eq!(snap(1.0), 1.0);
        assert_eq!(snap(15.9), 1.0);
        assert_eq!(snap(1.0 / 15.9), 1.0);
        assert_eq!(snap(16.0), 16.0);
        assert_eq!(snap(1.0 / 16.0), 1.0 / 16.0);
        assert_eq!(snap(17.0), 16.0);
        assert_eq!(snap(23.0), 32.0); // log2 23 = 4.52
        assert_eq!(snap(0.002), 2f64.powi(-9)); // log2 0.002 = −8.97
        assert_eq!(snap(1e6), 2f64.powi(20));
        assert_eq!(snap(0.0), 1.0);
        assert_eq!(snap(-3.0), 1.0);
        assert_eq!(snap(f64::NAN), 1.0);
        assert_eq!(snap(f64::INFINITY), 1.0);
    }

    #[test]
    fn a_unit_change_is_first_and_second_order_in_magnitude() {
        assert_eq!(unit_change(-3.0, 0.0, 2.0), 6.0);
        assert_eq!(unit_change(0.0, 2.0, 4.0), 16.0); // u² moved by 4
        assert_eq!(unit_change(1.0, -2.0, 3.0), 12.0);
    }
}
