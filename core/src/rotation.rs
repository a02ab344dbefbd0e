//! Rotations for problem files: elementary rotations and the x-y-z Euler angles.
//!
//! `R = Rx(φ) Ry(θ) Rz(ψ)` maps body vectors to lab vectors (the fish paper's
//! (A1)); the body angular velocity is `ω = W(θ, ψ) η̇` with `η = (φ, θ, ψ)`
//! and
//!
//! ```text
//! W = [[ cosθ cosψ,  sinψ, 0 ],
//!      [−cosθ sinψ,  cosψ, 0 ],
//!      [ sinθ,       0,    1 ]]          (A2)
//! ```
//!
//! singular at `θ = ±90°`. All functions are generic over the number type, so
//! they can be called inside any problem-file expression. What does not live
//! here: singularity-free parametrizations (future work).

use nalgebra::{Matrix3, Vector3};

use crate::scalar::{Dual, Real};

/// Rotation about the x axis by `a`.
pub fn rx<D: Dual>(a: Real<D>) -> Matrix3<Real<D>> {
    let (s, c) = a.sin_cos();
    let (o, z) = (Real::constant(1.0), Real::constant(0.0));
    Matrix3::new(o, z, z, z, c, -s, z, s, c)
}

/// Rotation about the y axis by `a`.
pub fn ry<D: Dual>(a: Real<D>) -> Matrix3<Real<D>> {
    let (s, c) = a.sin_cos();
    let (o, z) = (Real::constant(1.0), Real::constant(0.0));
    Matrix3::new(c, z, s, z, o, z, -s, z, c)
}

/// Rotation about the z axis by `a`.
pub fn rz<D: Dual>(a: Real<D>) -> Matrix3<Real<D>> {
    let (s, c) = a.sin_cos();
    let (o, z) = (Real::constant(1.0), Real::constant(0.0));
    Matrix3::new(c, -s, z, s, c, z, z, z, o)
}

/// `R = Rx(φ) Ry(θ) Rz(ψ)`, written out as (A1).
pub fn euler_xyz<D: Dual>(phi: Real<D>, theta: Real<D>, psi: Real<D>) -> Matrix3<Real<D>> {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    Matrix3::new(
        ct * cp,
        -ct * sp,
        st,
        cf * sp + sf * st * cp,
        cf * cp - sf * st * sp,
        -sf * ct,
        sf * sp - cf * st * cp,
        sf * cp + cf * st * sp,
        cf * ct,
    )
}

/// The body angular-velocity map `W(θ, ψ)` of (A2): `ω = W η̇`.
pub fn body_rate_map<D: Dual>(theta: Real<D>, psi: Real<D>) -> Matrix3<Real<D>> {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    let (o, z) = (Real::constant(1.0), Real::constant(0.0));
    Matrix3::new(ct * cp, sp, z, -ct * sp, cp, z, st, z, o)
}

/// A vector of three numbers of any kind convertible to `Real<D>` (`f64` or `Real<D>`).
pub fn vec3<D: Dual>(
    a: impl Into<Real<D>>,
    b: impl Into<Real<D>>,
    c: impl Into<Real<D>>,
) -> Vector3<Real<D>> {
    Vector3::new(a.into(), b.into(), c.into())
}

/// `A diag(d) Aᵀ` for a 3 × 3 `A` and constant `d`: a congruence with a diagonal matrix.
///
/// The result is symmetric: the upper triangle is computed, the lower copied.
pub fn congruence_diag<D: Dual>(a: &Matrix3<Real<D>>, d: [f64; 3]) -> Matrix3<Real<D>> {
    let mut out = Matrix3::from_element(Real::constant(0.0));
    for i in 0..3 {
        let ad: [Real<D>; 3] = std::array::from_fn(|k| a[(i, k)] * d[k]);
        for j in i..3 {
            let e = ad[0] * a[(j, 0)] + ad[1] * a[(j, 1)] + ad[2] * a[(j, 2)];
            out[(i, j)] = e;
            out[(j, i)] = e;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(x: f64) -> Real<f64> {
        Real::constant(x)
    }

    #[test]
    fn euler_xyz_is_the_product_of_elementary_rotations() {
        let (f, t, p) = (0.3, -0.7, 1.9);
        let a = euler_xyz(r(f), r(t), r(p));
        let b = rx(r(f)) * ry(r(t)) * rz(r(p));
        for i in 0..9 {
            assert!((a[i].re() - b[i].re()).abs() < 1e-15);
        }
    }

    #[test]
    fn body_rate_map_gives_the_body_angular_velocity() {
        // ω̂ = Rᵀ Ṙ, with Ṙ by central differences along η̇.
        let eta = [0.4, 0.2, -1.1];
        let rate = [0.7, -0.3, 0.5];
        let e = 1e-6;
        let at = |s: f64| {
            euler_xyz(
                r(eta[0] + s * rate[0]),
                r(eta[1] + s * rate[1]),
                r(eta[2] + s * rate[2]),
            )
        };
        let rdot = (at(e) - at(-e)) / r(2.0 * e);
        let omega_hat = at(0.0).transpose() * rdot;
        let w = body_rate_map(r(eta[1]), r(eta[2])) * vec3::<f64>(rate[0], rate[1], rate[2]);
        assert!((omega_hat[(2, 1)].re() - w[0].re()).abs() < 1e-8);
        assert!((omega_hat[(0, 2)].re() - w[1].re()).abs() < 1e-8);
        assert!((omega_hat[(1, 0)].re() - w[2].re()).abs() < 1e-8);
    }

    #[test]
    fn positive_pitch_tilts_the_nose_down() {
        let a = euler_xyz(r(0.0), r(0.3), r(0.0));
        assert!(a[(2, 0)].re() < 0.0);
    }
}
