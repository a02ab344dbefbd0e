//! The units a fish strike is solved in: a power of two of length and one
//! of time that make it the geometrically similar strike of a fish of about
//! the reference's size (spec §7) over about the reference's duration.
//!
//! The strike is similar under `l → k l`, `t → s t` at a fixed density:
//! masses scale by `k³`, forces by `k⁴/s²`, torques and the Lagrangian by
//! `k⁵/s²`, `C_d` by `k⁸/s³` (the cost scales `a_i = sqrt(m/J_i)` by `1/k`).
//! So a fish ten times the paper's length, or a strike a thousand times
//! shorter, is the reference strike in other units — but the solver's
//! absolute tolerances see it as another problem: at `l1 = 41 cm` the DEL
//! rows' round-off lies above `constraint_tol`, and a straight-line solve
//! ended `numerical_error` (BENCHMARKS.md, "The reference strike in other
//! units"). Stated in these units ([`dmoc_core::transcription::Units`]) the
//! solver sees the strike of a 5 cm fish instead.
//!
//! The units are powers of two, so that the program in them is the similar
//! one bit for bit, and they are `1` for a body within a factor of two of
//! the reference's size and a duration within a factor of two of its:
//! every instance of the paper's ranges, and of the benchmark sets, is
//! solved exactly as stated.

use dmoc_core::transcription::Units;
use dmoc_core::transcription::units::power_of_two_beyond;

use super::body::Body;

/// The semi-axes of the reference body (spec §7), cm.
pub const REFERENCE_SEMI_AXES: [f64; 3] = [4.105, 0.399, 0.851];

/// The duration of the reference strike (spec §7), s.
pub const REFERENCE_DURATION: f64 = 0.6333;

/// The length and time units of a strike, relative to centimetres and
/// seconds (powers of two).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct FishUnits {
    /// The length unit `k`, cm.
    pub length: f64,
    /// The time unit `s`, s.
    pub time: f64,
}

impl FishUnits {
    /// The units of a strike of `body` over `duration` (the guess's, if free):
    /// the powers of two nearest the ratios of the body's size `(l1 l2 l3)^⅓`
    /// and of the duration to the reference's, or `1` within a factor of two.
    pub fn of(body: &Body, duration: f64) -> Self {
        let size = |l: &[f64; 3]| (l[0] * l[1] * l[2]).cbrt();
        FishUnits {
            length: power_of_two_near(size(&body.semi_axes) / size(&REFERENCE_SEMI_AXES)),
            time: power_of_two_near(duration / REFERENCE_DURATION),
        }
    }

    /// Whether both units are `1`: the strike is solved as stated.
    pub fn is_identity(&self) -> bool {
        self.length == 1.0 && self.time == 1.0
    }

    /// The spec's units (`None` when [identity](Self::is_identity)):
    /// positions and the nose in `k`, angles in rad, forces in `k⁴/s²` and
    /// torques in `k⁵/s²` (mass `k³` at a fixed density), the Lagrangian in
    /// `k⁵/s²`, the objective in `k⁸/s³`.
    pub fn spec_units(&self) -> Option<Units> {
        if self.is_identity() {
            return None;
        }
        let (k, s) = (self.length, self.time);
        let mass = k * k * k;
        let force = mass * k / (s * s);
        let torque = force * k;
        Some(Units {
            time: s,
            coordinates: vec![k, k, k, 1.0, 1.0, 1.0],
            controls: vec![force, force, force, torque, torque, torque],
            energy: torque,
            objective: force * force * s,
            outputs: vec![("nose".to_string(), k)],
            node_constraints: Vec::new(),
            midpoint_constraints: Vec::new(),
        })
    }
}

/// `2^round(log₂ r)`, or `1` when `r` is within a factor of two of `1`.
fn power_of_two_near(r: f64) -> f64 {
    power_of_two_beyond(r, 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn powers_of_two_beyond_a_factor_of_two_and_one_within() {
        assert_eq!(power_of_two_near(1.0), 1.0);
        assert_eq!(power_of_two_near(1.99), 1.0);
        assert_eq!(power_of_two_near(0.51), 1.0);
        assert_eq!(power_of_two_near(2.0), 2.0);
        assert_eq!(power_of_two_near(10.0), 8.0);
        assert_eq!(power_of_two_near(0.1), 0.125);
        assert_eq!(power_of_two_near(1000.0), 1024.0);
        assert_eq!(power_of_two_near(0.001), 1.0 / 1024.0);
    }

    #[test]
    fn the_reference_and_the_paper_ranges_are_solved_as_stated() {
        // The constants are the embedded reference instance's.
        let inst =
            crate::fish::instance::parse(crate::fish::instance::REFERENCE_INSTANCE, "reference")
                .unwrap();
        assert_eq!(inst.body.semi_axes, REFERENCE_SEMI_AXES);
        assert_eq!(inst.spec.duration, REFERENCE_DURATION);
        assert_eq!(inst.spec.units, None);
        let reference = Body::from_semi_axes(REFERENCE_SEMI_AXES).unwrap();
        assert!(FishUnits::of(&reference, REFERENCE_DURATION).is_identity());
        // The paper's extremes: l1 ∈ [4.06, 5.05], l2 ∈ [0.39, 0.46],
        // l3 ∈ [0.85, 1.08]; 22–66 frames at 60 Hz.
        for l in [[4.06, 0.39, 0.85], [5.05, 0.46, 1.08]] {
            let body = Body::from_semi_axes(l).unwrap();
            for frames in [22.0, 66.0] {
                let u = FishUnits::of(&body, frames / 60.0);
                assert!(u.is_identity(), "{l:?}, {frames} frames: {u:?}");
                assert!(u.spec_units().is_none());
            }
        }
        let big = Body::from_semi_axes([41.05, 3.99, 8.51]).unwrap();
        let u = FishUnits::of(&big, 0.6333e-3);
        assert_eq!((u.length, u.time), (8.0, 1.0 / 1024.0));
        let units = u.spec_units().unwrap();
        assert_eq!(units.outputs, vec![("nose".to_string(), 8.0)]);
        assert_eq!(units.controls[0], 8f64.powi(4) * 1024f64.powi(2));
        assert_eq!(units.objective, 8f64.powi(8) * 1024f64.powi(3));
    }
}
