//! A free rigid body in Euler angles `R = Rx(φ) Ry(θ) Rz(ψ)`, driven by
//! body-frame torques.
//!
//! `L = ½ ωᵀ I ω` with `ω = W(θ, ψ) η̇`, so the mass matrix is `Wᵀ I W`; it
//! depends on `θ` and `ψ` only. The roll angle `φ` is cyclic: a rotation of
//! the laboratory about its x axis shifts `φ`, and its momentum `p_φ` is the
//! spatial angular momentum about that axis (conserved exactly by the
//! variational integrator, by the discrete Noether theorem).

dmoc_core::problem! {
    /// A free rigid body in x-y-z Euler angles, driven by body torques.
    pub RigidBody {
        params { i1 = 1.0, i2 = 2.0, i3 = 3.0 }
        coords { phi, theta, psi }
        controls { t1, t2, t3 }
        mass_matrix {
            let w = dmoc_core::rotation::body_rate_map(q.theta, q.psi);
            let inertia = nalgebra::Matrix3::from_diagonal(&dmoc_core::rotation::vec3(i1, i2, i3));
            w.transpose() * inertia * w
        }
        forces {
            let t = dmoc_core::rotation::body_rate_map(q.theta, q.psi).transpose()
                * dmoc_core::rotation::vec3(u.t1, u.t2, u.t3);
            phi: t[0], theta: t[1], psi: t[2]
        }
        cost { u.t1 * u.t1 + u.t2 * u.t2 + u.t3 * u.t3 }
    }
}
