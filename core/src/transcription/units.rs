//! The units a spec's quantities are measured in, relative to those the
//! solver is tuned for: per coordinate and control, and the units of time,
//! energy and the objective.
//!
//! A spec without units is solved as it is stated. With units, the solver
//! works on the transcription in them ([`crate::in_units`]): each variable
//! and row divided by its unit, which [`Layout::nlp_units`] assigns — a
//! coordinate's DEL rows are momenta, in `energy · time / coordinate`, a
//! free step in the time unit, a prescribed final velocity in
//! `coordinate / time`. A problem whose natural size differs from the
//! solver's by orders of magnitude (a fish ten times the paper's, a strike a
//! thousand times shorter) states its units so that in them it is of
//! ordinary size; results come back in the spec's own units. A spec that
//! states none can have them measured ([`super::characteristic_units()`]).

use super::Layout;
use crate::in_units::NlpUnits;

/// The units of a spec's quantities (all positive and finite).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Units {
    /// The unit of time (the step `h`, the node times).
    pub time: f64,
    /// The unit of each coordinate `q_i`.
    pub coordinates: Vec<f64>,
    /// The unit of each control `u_j`.
    pub controls: Vec<f64>,
    /// The unit of the Lagrangian, an energy: coordinate `i`'s DEL rows,
    /// momenta, are in `energy · time / coordinates[i]`.
    pub energy: f64,
    /// The unit of the objective (`C_d` with the time term of a free horizon).
    pub objective: f64,
    /// The unit of outputs of the problem file, by name (every row of a
    /// prescribed one); an output not listed is in the solver's units.
    pub outputs: Vec<(String, f64)>,
    /// The unit of each node constraint of the problem file.
    pub node_constraints: Vec<f64>,
    /// The unit of each midpoint constraint of the problem file.
    pub midpoint_constraints: Vec<f64>,
}

impl Units {
    /// Every unit with its name, for validation and messages.
    pub(crate) fn named(&self) -> impl Iterator<Item = (String, f64)> + '_ {
        [
            ("time".to_string(), self.time),
            ("energy".to_string(), self.energy),
            ("objective".to_string(), self.objective),
        ]
        .into_iter()
        .chain(indexed("coordinate", &self.coordinates))
        .chain(indexed("control", &self.controls))
        .chain(
            self.outputs
                .iter()
                .map(|(name, u)| (format!("output `{name}`"), *u)),
        )
        .chain(indexed("node constraint", &self.node_constraints))
        .chain(indexed("midpoint constraint", &self.midpoint_constraints))
    }
}

/// The power of two nearest `x` (in the logarithm), or `1` when `x` lies
/// within a factor `factor` of one (`1/factor < x < factor`) or is not a
/// positive finite number: a unit that leaves a quantity of about ordinary
/// size as stated, and scales the others exactly.
pub fn power_of_two_beyond(x: f64, factor: f64) -> f64 {
    let e = x.log2();
    if !e.is_finite() || e.abs() < factor.log2() {
        1.0
    } else {
        // |e| ≤ ~1100 for any positive finite f64, so the cast is exact.
        2f64.powi(e.round() as i32)
    }
}

fn indexed<'a>(what: &'a str, v: &'a [f64]) -> impl Iterator<Item = (String, f64)> + 'a {
    v.iter()
        .enumerate()
        .map(move |(i, &u)| (format!("{what} {i}"), u))
}

impl Layout {
    /// The units of this layout's variables and rows in `units` (whose
    /// vectors [`super::Spec::validate`] checked against the problem), with
    /// `output_rows` the unit of every terminal output row.
    pub fn nlp_units(&self, units: &Units, output_rows: &[f64]) -> NlpUnits {
        let (q, tau) = (&units.coordinates, units.time);
        let mut variables = vec![1.0; self.num_variables()];
        for k in 0..self.nodes {
            for (idx, d) in self.q(k).zip(q) {
                variables[idx] = *d;
            }
            for (idx, d) in self.u(k).zip(&units.controls) {
                variables[idx] = *d;
            }
        }
        if let Some(r) = self.end_velocity() {
            for (idx, d) in r.zip(q) {
                variables[idx] = d / tau;
            }
        }
        if let Some(h) = self.h() {
            variables[h] = tau;
        }
        let mut constraints = vec![1.0; self.num_constraints()];
        // A momentum ∂L/∂q̇_i: energy · time / q_i (A13–A15).
        let momentum: Vec<f64> = q.iter().map(|d| units.energy * tau / d).collect();
        for k in 0..self.nodes {
            if let Some(r) = self.del_rows(k) {
                for (row, e) in r.zip(&momentum) {
                    constraints[row] = *e;
                }
            }
            for (row, e) in self.node_constraint_rows(k).zip(&units.node_constraints) {
                constraints[row] = *e;
            }
            if k + 1 < self.nodes {
                for (row, e) in self
                    .midpoint_constraint_rows(k)
                    .zip(&units.midpoint_constraints)
                {
                    constraints[row] = *e;
                }
            }
        }
        for (row, e) in self.output_rows().zip(output_rows) {
            constraints[row] = *e;
        }
        NlpUnits {
            variables,
            constraints,
            objective: units.objective,
        }
    }
}
