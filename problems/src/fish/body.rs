//! Body physics of the fish-strike problem (`shared/spec/fish-strike.md` §1):
//! the solid, neutrally buoyant ellipsoid with semi-axes `l = (l1, l2, l3)`
//! along body x (forward), y (left), z (up); its mass `m`; Lamb's coefficients
//! `α0, β0, γ0`; the added masses `ma_i` and added moments `Ja_i`; the body
//! moments `Jb_i`; the effective diagonal matrices `M`, `J` of (2.3); and the
//! cost scales `a_i` of (2.7). Units: cm, g, s. The Kirchhoff dynamics, the
//! discretization and the problem file live elsewhere; this module only turns
//! three lengths into these constants.
//!
//! Lamb's coefficients are evaluated in closed form through Carlson's
//! symmetric elliptic integral `R_D` (duplication algorithm, Carlson 1995):
//! `α0 = (2/3) l1 l2 l3 R_D(l2², l3², l1²)` and cyclically. This gives the
//! integrals to a few ulps with no quadrature (and no dependency), and `R_D`
//! is well conditioned for the slender, unequal-axis bodies used here: the
//! duplication steps only add positive terms. The added moments need the
//! differences `γ0 − β0` etc., which cancel catastrophically for nearly equal
//! semi-axes; they are computed instead from the divided difference
//! `(γ0 − β0) / (l2² − l3²) = l1 l2 l3 ∫ dλ / ((l2²+λ)(l3²+λ)Δ(λ))`, evaluated
//! by the same duplication with the factor `l2² − l3²` cancelled analytically
//! (see `lamb_divided_difference`), so a body of revolution gets its added
//! moment about the symmetry axis as an exact 0, and nearby bodies a
//! continuous value.

use std::f64::consts::PI;
use std::fmt::Write as _;

/// Fluid density `rho` in g/cm³; the body is neutrally buoyant, so also its density (spec §1).
pub const FLUID_DENSITY: f64 = 1.0;

/// The ellipsoid's mass, added masses and moments, effective `M`, `J` and cost scales (spec §1).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Body {
    /// Semi-axes `l = (l1, l2, l3)` along body x, y, z, cm.
    pub semi_axes: [f64; 3],
    /// Body mass `m = rho · 4/3 · π · l1 l2 l3`, g.
    pub mass: f64,
    /// Lamb's coefficients `(α0, β0, γ0)`, dimensionless, summing to 2.
    pub lamb: [f64; 3],
    /// Added masses `ma_i = α0/(2−α0) · m` (β0, γ0 for i = 2, 3), g.
    pub added_mass: [f64; 3],
    /// Added moments of inertia `Ja_i`, g cm².
    pub added_inertia: [f64; 3],
    /// Body moments of inertia `Jb_i`, e.g. `Jb1 = m (l2²+l3²)/5`, g cm².
    pub body_inertia: [f64; 3],
    /// Effective masses `M_i = m + ma_i` (the paper's m1, m2, m3), g.
    pub effective_mass: [f64; 3],
    /// Effective moments `J_i = Jb_i + Ja_i` (the paper's j1, j2, j3), g cm².
    pub effective_inertia: [f64; 3],
    /// Cost scales `a_i = sqrt(m / J_i)` of (2.7), 1/cm.
    pub cost_scale: [f64; 3],
}

/// Why a set of semi-axes does not describe a usable ellipsoid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BodyError {
    /// A semi-axis is zero or negative (`axis` is 1, 2 or 3 as in l1, l2, l3).
    #[error("semi-axis l{axis} must be positive, got {value} cm")]
    NonPositiveAxis {
        /// 1, 2 or 3.
        axis: usize,
        /// The offending value, cm.
        value: f64,
    },
    /// A semi-axis is NaN or infinite (`axis` is 1, 2 or 3 as in l1, l2, l3).
    #[error("semi-axis l{axis} must be a finite number, got {value} cm")]
    NotFinite {
        /// 1, 2 or 3.
        axis: usize,
        /// The offending value, cm.
        value: f64,
    },
    /// The semi-axes are valid but so extreme that a quantity overflows or underflows f64.
    #[error(
        "semi-axes l = {semi_axes:?} cm are too extreme: {quantity} is not a finite positive number"
    )]
    NotRepresentable {
        /// The semi-axes as given, cm.
        semi_axes: [f64; 3],
        /// Name of the first quantity that failed.
        quantity: &'static str,
    },
}

impl Body {
    /// Computes every spec §1 quantity of the solid ellipsoid with semi-axes `l` (cm).
    pub fn from_semi_axes(l: [f64; 3]) -> Result<Body, BodyError> {
        for (i, &value) in l.iter().enumerate() {
            let axis = i + 1;
            if !value.is_finite() {
                return Err(BodyError::NotFinite { axis, value });
            }
            if value <= 0.0 {
                return Err(BodyError::NonPositiveAxis { axis, value });
            }
        }
        let mass = FLUID_DENSITY * 4.0 / 3.0 * PI * l[0] * l[1] * l[2];

        // Work with the shape l/L (largest semi-axis 1): α0, β0, γ0 are scale-free
        // and Ja_i / (m L²) too, so nothing overflows for large or small bodies.
        let scale = l[0].max(l[1]).max(l[2]);
        let s = l.map(|li| li / scale);
        let s2 = s.map(|si| si * si);
        let vol = s[0] * s[1] * s[2];

        // Axis i together with the two axes that follow it cyclically:
        // (i, j, k) = (1, 2, 3), (2, 3, 1), (3, 1, 2) as 0-based indices.
        let cyc = |i: usize| (i, (i + 1) % 3, (i + 2) % 3);

        // Spec §1: α0 = l1 l2 l3 ∫ dλ / ((l1²+λ) Δ(λ)) = (2/3) l1 l2 l3 R_D(l2², l3², l1²),
        // β0 = (2/3) l1 l2 l3 R_D(l3², l1², l2²), γ0 = (2/3) l1 l2 l3 R_D(l1², l2², l3²).
        let lamb = [0, 1, 2].map(|i| {
            let (i, j, k) = cyc(i);
            2.0 / 3.0 * vol * carlson_rd(s2[j], s2[k], s2[i])
        });

        // Spec §1: ma_i = α0/(2−α0) · m, and likewise with β0, γ0.
        let added_mass = lamb.map(|c| c / (2.0 - c) * mass);

        // Spec §1, Lamb's added moment about x:
        //   Ja1 = (m/5) (l2²−l3²)² (γ0−β0) / (2(l2²−l3²) + (l2²+l3²)(β0−γ0)),
        // and the cycle (1,2,3) → (2,3,1) gives
        //   Ja2 = (m/5) (l3²−l1²)² (α0−γ0) / (2(l3²−l1²) + (l3²+l1²)(γ0−α0)),
        //   Ja3 = (m/5) (l1²−l2²)² (β0−α0) / (2(l1²−l2²) + (l1²+l2²)(α0−β0)).
        // With (i, j, k) cyclic, δ = l_j² − l_k² and the divided difference
        //   K = (c_k − c_j)/δ = l1 l2 l3 ∫ dλ / ((l_j²+λ)(l_k²+λ) Δ(λ))   (c = α0, β0, γ0),
        // one power of δ cancels exactly:  Ja_i = (m/5) δ² K / (2 − (l_j² + l_k²) K).
        // The denominator equals c_i + 2 l1 l2 l3 ∫ λ dλ / ((l_j²+λ)(l_k²+λ)Δ) > c_i > 0,
        // and δ = 0 (a body of revolution about axis i) gives exactly Ja_i = 0.
        let added_inertia = [0, 1, 2].map(|i| {
            let (i, j, k) = cyc(i);
            let delta = s2[j] - s2[k];
            let kk = vol * lamb_divided_difference(s2[i], s2[j], s2[k]);
            mass / 5.0 * scale * scale * (delta * delta * kk / (2.0 - (s2[j] + s2[k]) * kk))
        });

        // Spec §1: Jb1 = m (l2²+l3²)/5, Jb2 = m (l1²+l3²)/5, Jb3 = m (l1²+l2²)/5.
        let body_inertia = [0, 1, 2].map(|i| {
            let (_, j, k) = cyc(i);
            mass * (l[j] * l[j] + l[k] * l[k]) / 5.0
        });

        // (2.3): M = diag(m + ma_i), J = diag(Jb_i + Ja_i).
        let effective_mass = added_mass.map(|ma| mass + ma);
        let effective_inertia = [0, 1, 2].map(|i| body_inertia[i] + added_inertia[i]);
        // (2.7): a_i = sqrt(m / J_i).
        let cost_scale = effective_inertia.map(|ji| (mass / ji).sqrt());

        // Everything must be finite and positive, except the added moments, which may be 0.
        let positive: [(&'static str, &[f64]); 7] = [
            ("the mass m", &[mass]),
            ("a Lamb coefficient", &lamb),
            ("an added mass ma_i", &added_mass),
            ("a body moment Jb_i", &body_inertia),
            ("an effective mass M_i", &effective_mass),
            ("an effective moment J_i", &effective_inertia),
            ("a cost scale a_i", &cost_scale),
        ];
        let bad = positive
            .into_iter()
            .find(|(_, vs)| !vs.iter().all(|v| v.is_finite() && *v > 0.0))
            .map(|(name, _)| name)
            .or_else(|| {
                let ok = added_inertia.iter().all(|v| v.is_finite() && *v >= 0.0);
                (!ok).then_some("an added moment Ja_i")
            });
        if let Some(quantity) = bad {
            return Err(BodyError::NotRepresentable {
                semi_axes: l,
                quantity,
            });
        }

        Ok(Body {
            semi_axes: l,
            mass,
            lamb,
            added_mass,
            added_inertia,
            body_inertia,
            effective_mass,
            effective_inertia,
            cost_scale,
        })
    }

    /// A short human-readable multi-line table of all the quantities with units (used by `dmoc fish body`).
    pub fn summary(&self) -> String {
        let rows: [(&str, &str, [f64; 3]); 9] = [
            ("semi-axis l_i", "cm", self.semi_axes),
            ("Lamb coefficient (α0 β0 γ0)", "-", self.lamb),
            ("added mass ma_i", "g", self.added_mass),
            ("effective mass M_i = m + ma_i", "g", self.effective_mass),
            ("body moment Jb_i", "g cm²", self.body_inertia),
            ("added moment Ja_i", "g cm²", self.added_inertia),
            (
                "effective moment J_i = Jb_i + Ja_i",
                "g cm²",
                self.effective_inertia,
            ),
            ("cost scale a_i = sqrt(m/J_i)", "1/cm", self.cost_scale),
            (
                "radius of gyration 1/a_i",
                "cm",
                self.cost_scale.map(|a| 1.0 / a),
            ),
        ];
        let mut out = String::new();
        let _ = writeln!(
            out,
            "solid ellipsoid, neutrally buoyant in fluid of density {FLUID_DENSITY} g/cm³ (spec §1)"
        );
        let _ = writeln!(out, "mass m = {} g", sig(self.mass));
        let _ = writeln!(
            out,
            "{:<36} {:>15} {:>15} {:>15}  unit",
            "quantity", "x (surge/roll)", "y (sway/pitch)", "z (heave/yaw)"
        );
        for (name, unit, v) in rows {
            let [v1, v2, v3] = v.map(sig);
            let _ = writeln!(out, "{name:<36} {v1:>15} {v2:>15} {v3:>15}  {unit}");
        }
        out
    }
}

/// Formats `v` with 6 significant figures (fixed notation for moderate magnitudes).
fn sig(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let exp = v.abs().log10().floor() as i32;
    if (-4..6).contains(&exp) {
        format!("{:.*}", (5 - exp) as usize, v)
    } else {
        format!("{v:.5e}")
    }
}

/// Carlson's R_D(x, y, z) = (3/2) ∫0^∞ dt / ((t+z) sqrt((t+x)(t+y)(t+z))) (public: other code may reuse it).
///
/// Duplication algorithm of Carlson (1995), "Numerical computation of real or
/// complex elliptic integrals", Numer. Algorithms 10, 13–26, with the fifth-order
/// series at the end. Domain: x, y ≥ 0 with x + y > 0, z > 0, all finite (and
/// not near f64::MAX); outside it the result is NaN.
pub fn carlson_rd(x: f64, y: f64, z: f64) -> f64 {
    let in_domain = x >= 0.0 && y >= 0.0 && z > 0.0 && x + y > 0.0 && (x + y + z).is_finite();
    if !in_domain {
        return f64::NAN;
    }
    // Carlson's tolerance r: the truncation error of the series is below r.
    const R: f64 = f64::EPSILON / 4.0;
    let a0 = (x + y + 3.0 * z) / 5.0;
    let q = (R / 4.0).powf(-1.0 / 6.0) * (a0 - x).abs().max((a0 - y).abs()).max((a0 - z).abs());
    let (mut xm, mut ym, mut zm, mut am) = (x, y, z, a0);
    let mut pow4 = 1.0; // 4^(-m)
    let mut sum = 0.0;
    // Stop once 4^(-m) Q < |A_m|; the deviations then are below (r/4)^(1/6).
    while pow4 * q >= am.abs() {
        let (sx, sy, sz) = (xm.sqrt(), ym.sqrt(), zm.sqrt());
        let lam = sx * (sy + sz) + sy * sz;
        sum += pow4 / (sz * (zm + lam));
        xm = 0.25 * (xm + lam);
        ym = 0.25 * (ym + lam);
        zm = 0.25 * (zm + lam);
        am = 0.25 * (am + lam);
        pow4 *= 0.25;
    }
    let xx = (a0 - x) * pow4 / am;
    let yy = (a0 - y) * pow4 / am;
    let zz = -(xx + yy) / 3.0;
    let xy = xx * yy;
    let z2 = zz * zz;
    let e2 = xy - 6.0 * z2;
    let e3 = (3.0 * xy - 8.0 * z2) * zz;
    let e4 = 3.0 * (xy - z2) * z2;
    let e5 = xy * z2 * zz;
    let series = 1.0 - 3.0 / 14.0 * e2 + e3 / 6.0 + 9.0 / 88.0 * e2 * e2
        - 3.0 / 22.0 * e4
        - 9.0 / 52.0 * e2 * e3
        + 3.0 / 26.0 * e5;
    pow4 / (am * am.sqrt()) * series + 3.0 * sum
}

/// `∫0^∞ dt / ((t+x)^(1/2) (t+y)^(3/2) (t+z)^(3/2))`, the divided difference
/// `(2/3) (R_D(x,y,z) − R_D(x,z,y)) / (y − z)`, without cancellation (also at y = z).
///
/// The R_D duplication maps (x, y, z) and (x, z, y) through the same λ_m, so
/// the difference of the two duplication sums is `3 Σ 4^(-m) (h(z_m) − h(y_m))`
/// with `h(u) = 1/(√u (u+λ_m))` and `y_m − z_m = (y − z) 4^(-m)` exactly. The
/// factor `y_m − z_m` is divided out of `h(z_m) − h(y_m)` analytically:
/// `(h(z) − h(y))/(y − z) = (y + √(yz) + z + λ) / ((√y+√z) √y √z (y+λ)(z+λ))`.
/// Calling that quotient `g_m` (at step m), the integral is `2 Σ_{m<M} 16^(-m) g_m`
/// plus the remainder `16^(-M)` times the same integral at `(x_M, y_M, z_M)`; the
/// remainder is approximated by `(2/5) A^(-5/2)`, its value when all three
/// arguments equal `A = (x+3y+3z)/7`, and M is chosen so it is below 1e-3 ulp.
/// Domain: x ≥ 0, y > 0, z > 0, all finite.
fn lamb_divided_difference(x: f64, y: f64, z: f64) -> f64 {
    if !(x >= 0.0 && y > 0.0 && z > 0.0 && (x + y + z).is_finite()) {
        return f64::NAN;
    }
    let (mut xm, mut ym, mut zm) = (x, y, z);
    let mut w = 1.0; // 16^(-m)
    let mut sum = 0.0;
    loop {
        let a = (xm + 3.0 * ym + 3.0 * zm) / 7.0;
        let tail = w * 0.4 / (a * a * a.sqrt());
        // Both the remainder and its approximation are far below one ulp of the sum.
        if tail <= 1e-3 * f64::EPSILON * 2.0 * sum || w < 1e-60 {
            return 2.0 * sum + tail;
        }
        let (sx, sy, sz) = (xm.sqrt(), ym.sqrt(), zm.sqrt());
        let lam = sx * (sy + sz) + sy * sz;
        let g = (ym + sy * sz + zm + lam) / ((sy + sz) * sy * sz * (ym + lam) * (zm + lam));
        sum += w * g;
        xm = 0.25 * (xm + lam);
        ym = 0.25 * (ym + lam);
        zm = 0.25 * (zm + lam);
        w /= 16.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's reference ellipsoid (spec §7).
    const PAPER_L: [f64; 3] = [4.105, 0.399, 0.851];

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    /// Rounds to `n` significant figures.
    fn round_sig(v: f64, n: i32) -> f64 {
        let e = v.abs().log10().floor() as i32;
        let f = 10f64.powi(n - 1 - e);
        (v * f).round() / f
    }

    // ----- independent quadrature: λ = e^s, composite 20-point Gauss–Legendre -----

    /// Gauss–Legendre nodes and weights on [−1, 1] by Newton's method on P_n.
    fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
        (0..n)
            .map(|i| {
                let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
                let mut dp = 0.0;
                for _ in 0..100 {
                    let (mut p0, mut p1) = (1.0, x);
                    for k in 2..=n {
                        let kf = k as f64;
                        let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
                        p0 = p1;
                        p1 = p2;
                    }
                    dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                    let dx = p1 / dp;
                    x -= dx;
                    if dx.abs() < 1e-16 {
                        break;
                    }
                }
                (x, 2.0 / ((1.0 - x * x) * dp * dp))
            })
            .collect()
    }

    /// ∫0^∞ f(λ) dλ via λ = e^s over s ∈ [−100, 70] in unit panels (tails < 1e-20 here).
    fn quad_0_inf(f: impl Fn(f64) -> f64) -> f64 {
        let gl = gauss_legendre(20);
        let mut total = 0.0;
        for p in -100..70 {
            let mid = p as f64 + 0.5;
            for &(x, wt) in &gl {
                let lam = (mid + 0.5 * x).exp();
                total += 0.5 * wt * f(lam) * lam;
            }
        }
        total
    }

    fn delta(l: [f64; 3], lam: f64) -> f64 {
        ((l[0] * l[0] + lam) * (l[1] * l[1] + lam) * (l[2] * l[2] + lam)).sqrt()
    }

    /// α0, β0, γ0 by quadrature of the spec §1 integrals.
    fn lamb_by_quadrature(l: [f64; 3]) -> [f64; 3] {
        let v = l[0] * l[1] * l[2];
        [0, 1, 2].map(|i| v * quad_0_inf(|lam| 1.0 / ((l[i] * l[i] + lam) * delta(l, lam))))
    }

    /// Ja_1, Ja_2, Ja_3 spelled out literally from spec §1 with quadrature coefficients.
    fn added_inertia_literal(l: [f64; 3], m: f64) -> [f64; 3] {
        let [a0, b0, g0] = lamb_by_quadrature(l);
        let [l1s, l2s, l3s] = l.map(|x| x * x);
        let ja1 = m / 5.0 * (l2s - l3s).powi(2) * (g0 - b0)
            / (2.0 * (l2s - l3s) + (l2s + l3s) * (b0 - g0));
        let ja2 = m / 5.0 * (l3s - l1s).powi(2) * (a0 - g0)
            / (2.0 * (l3s - l1s) + (l3s + l1s) * (g0 - a0));
        let ja3 = m / 5.0 * (l1s - l2s).powi(2) * (b0 - a0)
            / (2.0 * (l1s - l2s) + (l1s + l2s) * (a0 - b0));
        [ja1, ja2, ja3]
    }

    const SHAPES: [[f64; 3]; 8] = [
        PAPER_L,
        [5.05, 0.46, 1.08],
        [1.0, 2.0, 3.0],
        [3.0, 1.0, 2.0],
        [100.0, 1.0, 1.5],  // strongly prolate
        [1.0, 50.0, 60.0],  // strongly oblate
        [0.02, 7.0, 0.3],   // very unequal, long axis along y
        [2.0, 2.0, 2.0001], // near sphere
    ];

    #[test]
    fn paper_numbers_to_three_significant_figures() {
        let b = Body::from_semi_axes(PAPER_L).expect("valid ellipsoid");
        let check = |name: &str, got: f64, paper: f64| {
            assert_eq!(
                round_sig(got, 3),
                round_sig(paper, 3),
                "{name}: computed {got}, paper {paper}"
            );
        };
        check("m", b.mass, 5.84);
        for (i, paper) in [6.04, 17.31, 8.39].into_iter().enumerate() {
            check(&format!("M{}", i + 1), b.effective_mass[i], paper);
        }
        for (i, paper) in [1.57, 27.78, 54.11].into_iter().enumerate() {
            check(&format!("J{}", i + 1), b.effective_inertia[i], paper);
        }
        for a in b.cost_scale {
            assert!((0.26..=1.93).contains(&a), "a_i = {a} outside [0.26, 1.93]");
        }
    }

    #[test]
    fn lamb_coefficients_sum_to_two() {
        for l in SHAPES {
            let b = Body::from_semi_axes(l).expect("valid ellipsoid");
            let sum: f64 = b.lamb.iter().sum();
            assert!(
                (sum - 2.0).abs() < 2e-14,
                "l = {l:?}: α0+β0+γ0 − 2 = {}",
                sum - 2.0
            );
        }
    }

    #[test]
    fn lamb_coefficients_match_quadrature() {
        for l in SHAPES {
            let b = Body::from_semi_axes(l).expect("valid ellipsoid");
            let q = lamb_by_quadrature(l);
            for (got, want) in b.lamb.into_iter().zip(q) {
                assert!(rel(got, want) < 1e-12, "l = {l:?}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn added_moments_match_literal_formula_with_quadrature() {
        // Axes well separated, so the literal spec formula (and its cycle) is well conditioned.
        for l in [
            PAPER_L,
            [5.05, 0.46, 1.08],
            [1.0, 2.0, 3.0],
            [3.0, 1.0, 2.0],
            [0.02, 7.0, 0.3],
        ] {
            let b = Body::from_semi_axes(l).expect("valid ellipsoid");
            let lit = added_inertia_literal(l, b.mass);
            for (i, (got, want)) in b.added_inertia.into_iter().zip(lit).enumerate() {
                assert!(
                    rel(got, want) < 1e-10,
                    "l = {l:?}, Ja{}: {got} vs {want}",
                    i + 1
                );
            }
        }
    }

    #[test]
    fn divided_difference_matches_quadrature() {
        for (x, y, z) in [
            (16.851025, 0.159201, 0.724201),
            (1.0, 1.0, 1.0),
            (0.0, 2.0, 1.0),
            (4.0, 0.3, 0.3 * (1.0 + 1e-6)),
            (1e-4, 9.0, 0.25),
        ] {
            let got = lamb_divided_difference(x, y, z);
            let want = quad_0_inf(|t| 1.0 / ((t + x).sqrt() * ((t + y) * (t + z)).powf(1.5)));
            assert!(rel(got, want) < 1e-12, "({x}, {y}, {z}): {got} vs {want}");
        }
        // Sphere: ∫ (t+μ)^(−7/2) dt = (2/5) μ^(−5/2).
        assert!(rel(lamb_divided_difference(4.0, 4.0, 4.0), 0.4 / 32.0) < 1e-15);
    }

    #[test]
    fn sphere_limit() {
        for r in [1.0, 0.37, 12.5] {
            let b = Body::from_semi_axes([r, r, r]).expect("valid sphere");
            let displaced = FLUID_DENSITY * 4.0 / 3.0 * PI * r * r * r;
            assert!(rel(b.mass, displaced) < 1e-15);
            for i in 0..3 {
                assert!((b.lamb[i] - 2.0 / 3.0).abs() < 1e-15, "α = {:?}", b.lamb);
                assert!(rel(b.added_mass[i], 0.5 * displaced) < 1e-14);
                assert_eq!(b.added_inertia[i], 0.0);
                assert!(rel(b.effective_inertia[i], 0.4 * displaced * r * r) < 1e-15);
            }
        }
    }

    #[test]
    fn prolate_spheroid_matches_lamb_closed_form() {
        for e in [0.3_f64, 0.8, 0.99, 0.9999] {
            let l1 = 2.5;
            let l2 = l1 * (1.0 - e * e).sqrt();
            let b = Body::from_semi_axes([l1, l2, l2]).expect("valid spheroid");
            // ln((1+e)/(1−e)), computed accurately.
            let log = e.ln_1p() - (-e).ln_1p();
            let e3 = e * e * e;
            let alpha0 = 2.0 * (1.0 - e * e) / e3 * (0.5 * log - e);
            let beta0 = 1.0 / (e * e) - (1.0 - e * e) / (2.0 * e3) * log;
            assert!(
                rel(b.lamb[0], alpha0) < 1e-12,
                "e = {e}: α0 {} vs {alpha0}",
                b.lamb[0]
            );
            assert!(
                rel(b.lamb[1], beta0) < 1e-12,
                "e = {e}: β0 {} vs {beta0}",
                b.lamb[1]
            );
            assert!(
                rel(b.lamb[2], beta0) < 1e-12,
                "e = {e}: γ0 {} vs {beta0}",
                b.lamb[2]
            );
            assert_eq!(
                b.added_inertia[0], 0.0,
                "e = {e}: Ja1 of a body of revolution"
            );
            assert!(rel(b.added_inertia[1], b.added_inertia[2]) < 1e-13);
        }
    }

    #[test]
    fn near_equal_axes_are_continuous() {
        let exact = Body::from_semi_axes([4.0, 0.8, 0.8]).expect("valid spheroid");
        let near = Body::from_semi_axes([4.0, 0.8 * (1.0 + 1e-9), 0.8]).expect("valid ellipsoid");
        // Ja1 ∝ (l2² − l3²)² ≈ 6e-19: finite, non-negative, negligible.
        assert!(near.added_inertia[0].is_finite() && near.added_inertia[0] >= 0.0);
        assert!(near.added_inertia[0] < 1e-15 * near.body_inertia[0]);
        for i in 0..3 {
            assert!(rel(near.lamb[i], exact.lamb[i]) < 1e-8);
            assert!(rel(near.effective_inertia[i], exact.effective_inertia[i]) < 1e-8);
        }
        for i in 1..3 {
            assert!(rel(near.added_inertia[i], exact.added_inertia[i]) < 1e-8);
        }
        // Slightly larger splits against the literal formula with quadrature coefficients:
        // it loses ~log10(1/split) digits to cancellation, the module must not.
        for split in [1e-3, 1e-4] {
            let l = [4.0, 0.8 * (1.0 + split), 0.8];
            let b = Body::from_semi_axes(l).expect("valid ellipsoid");
            let lit = added_inertia_literal(l, b.mass);
            let tol = 1e-12 / split;
            assert!(
                rel(b.added_inertia[0], lit[0]) < tol,
                "split {split}: {} vs {}",
                b.added_inertia[0],
                lit[0]
            );
            // Same quantity from the divided-difference integral by quadrature (no cancellation).
            let [_, l2s, l3s] = l.map(|x| x * x);
            let kk =
                l[0] * l[1] * l[2] * quad_0_inf(|t| 1.0 / ((t + l2s) * (t + l3s) * delta(l, t)));
            let d = l2s - l3s;
            let want = b.mass / 5.0 * d * d * kk / (2.0 - (l2s + l3s) * kk);
            assert!(
                rel(b.added_inertia[0], want) < 1e-12,
                "split {split}: {} vs {want}",
                b.added_inertia[0]
            );
        }
    }

    #[test]
    fn scaling_with_size() {
        let b = Body::from_semi_axes(PAPER_L).expect("valid ellipsoid");
        let big = Body::from_semi_axes(PAPER_L.map(|x| 2.0 * x)).expect("valid ellipsoid");
        assert!(rel(big.mass, 8.0 * b.mass) < 1e-15);
        for i in 0..3 {
            assert!(rel(big.lamb[i], b.lamb[i]) < 1e-15);
            assert!(rel(big.effective_mass[i], 8.0 * b.effective_mass[i]) < 1e-14);
            assert!(rel(big.effective_inertia[i], 32.0 * b.effective_inertia[i]) < 1e-14);
            assert!(rel(big.cost_scale[i], 0.5 * b.cost_scale[i]) < 1e-14);
        }
    }

    #[test]
    fn carlson_rd_reference_values() {
        // Carlson (1995) test values.
        assert!(rel(carlson_rd(0.0, 2.0, 1.0), 1.7972103521034) < 1e-13);
        assert!(rel(carlson_rd(2.0, 3.0, 4.0), 0.16510527294261) < 1e-13);
        // R_D(x, x, x) = x^(−3/2); symmetry in x, y; homogeneity of degree −3/2.
        assert!(rel(carlson_rd(4.0, 4.0, 4.0), 0.125) < 1e-15);
        assert!(rel(carlson_rd(2.0, 3.0, 4.0), carlson_rd(3.0, 2.0, 4.0)) < 1e-15);
        assert!(rel(carlson_rd(8.0, 12.0, 16.0), carlson_rd(2.0, 3.0, 4.0) / 8.0) < 1e-15);
        // Outside the domain: NaN, never a panic.
        for (x, y, z) in [
            (0.0, 0.0, 1.0),
            (-1.0, 1.0, 1.0),
            (1.0, 1.0, 0.0),
            (1.0, f64::NAN, 1.0),
        ] {
            assert!(carlson_rd(x, y, z).is_nan());
        }
    }

    #[test]
    fn carlson_rd_matches_quadrature() {
        for (x, y, z) in [
            (0.0, 2.0, 1.0),
            (2.0, 3.0, 4.0),
            (0.159201, 0.724201, 16.851025),
            (1e-6, 1.0, 1e-3),
            (1.0, 1.0, 1.0),
            (50.0, 0.01, 3.0),
        ] {
            let got = carlson_rd(x, y, z);
            let want = 1.5 * quad_0_inf(|t| 1.0 / ((t + z) * ((t + x) * (t + y) * (t + z)).sqrt()));
            assert!(
                rel(got, want) < 1e-12,
                "R_D({x}, {y}, {z}): {got} vs {want}"
            );
        }
        // A deterministic pseudo-random sweep over four decades of each argument.
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            10f64.powf(4.0 * (seed >> 11) as f64 / (1u64 << 53) as f64 - 2.0)
        };
        let mut worst = 0.0_f64;
        for _ in 0..200 {
            let (x, y, z) = (next(), next(), next());
            let got = carlson_rd(x, y, z);
            let want = 1.5 * quad_0_inf(|t| 1.0 / ((t + z) * ((t + x) * (t + y) * (t + z)).sqrt()));
            worst = worst.max(rel(got, want));
        }
        assert!(worst < 1e-14, "worst relative difference {worst:e}");
    }

    #[test]
    fn bad_input_is_an_error() {
        let cases: [([f64; 3], usize, bool); 8] = [
            ([0.0, 1.0, 1.0], 1, false),
            ([1.0, -0.5, 1.0], 2, false),
            ([1.0, 1.0, -0.0], 3, false),
            ([f64::NAN, 1.0, 1.0], 1, true),
            ([1.0, f64::INFINITY, 1.0], 2, true),
            ([1.0, 1.0, f64::NEG_INFINITY], 3, true),
            ([-1.0, f64::NAN, 1.0], 1, false),
            ([1.0, 1.0, -f64::MIN_POSITIVE], 3, false),
        ];
        for (l, axis_want, not_finite) in cases {
            match Body::from_semi_axes(l) {
                Err(BodyError::NonPositiveAxis { axis, value }) if !not_finite => {
                    assert_eq!(axis, axis_want);
                    assert_eq!(value.to_bits(), l[axis - 1].to_bits());
                }
                Err(BodyError::NotFinite { axis, .. }) if not_finite => assert_eq!(axis, axis_want),
                other => panic!("l = {l:?}: unexpected {other:?}"),
            }
        }
        let msg = Body::from_semi_axes([1.0, -2.0, 1.0])
            .unwrap_err()
            .to_string();
        assert!(msg.contains("l2") && msg.contains("-2"), "{msg}");
        let msg = Body::from_semi_axes([1.0, 1.0, f64::NAN])
            .unwrap_err()
            .to_string();
        assert!(msg.contains("l3") && msg.contains("NaN"), "{msg}");
        // Valid but unrepresentable in f64: an error, not a panic or NaN fields.
        for l in [
            [1e300, 1e300, 1e300],
            [1e-200, 1e-200, 1e-200],
            [1.0, 1.0, 1e-200],
        ] {
            assert!(
                matches!(
                    Body::from_semi_axes(l),
                    Err(BodyError::NotRepresentable { .. })
                ),
                "l = {l:?}"
            );
        }
    }

    #[test]
    fn summary_and_serialization() {
        let b = Body::from_semi_axes(PAPER_L).expect("valid ellipsoid");
        let s = b.summary();
        for needle in [
            "mass m", "α0", "M_i", "Ja_i", "J_i", "a_i", "g cm²", "1/cm", "4.10500",
        ] {
            assert!(s.contains(needle), "summary lacks {needle:?}:\n{s}");
        }
        let json = serde_json::to_value(b).expect("serializable");
        assert_eq!(
            json["effective_inertia"][1].as_f64(),
            Some(b.effective_inertia[1])
        );
        assert_eq!(json["semi_axes"][0].as_f64(), Some(4.105));
    }
}
