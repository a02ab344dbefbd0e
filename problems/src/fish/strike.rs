//! The fish strike (spec §1–§5), as a problem file.
//!
//! A neutrally buoyant ellipsoid in an ideal fluid: `L = ½ vᵀ M v + ½ ωᵀ J ω`
//! (A3) with `v = Rᵀ ḃ`, `ω = W(θ, ψ) η̇`, written in mass-matrix form
//! `M(q) = diag(R M Rᵀ, Wᵀ J W)` so that derivatives are taken in the space of
//! the three angles only. Body-frame force `F` and torque `T` act through
//! `Q(q, u) = (R F, Wᵀ T)`; the cost is `K = Σ F_i² + (a_i T_i)²` (2.7); the
//! pitch stays within `±84°`; the output `nose = b + R (l1, 0, 0)ᵀ` serves the
//! head-only terminal condition. The variants (fixed end velocity, head-only,
//! time-free) are their own files next to this one and reuse this system.

use dmoc_core::rotation::{body_rate_map, congruence_diag, euler_xyz};
use dmoc_core::{Dual, Real};
use nalgebra::Matrix3;

use super::body::Body;

/// `diag(a, b)` for two 3 × 3 blocks, as the 6 × 6 mass matrix.
pub fn block_diag<D: Dual>(a: &Matrix3<Real<D>>, b: &Matrix3<Real<D>>) -> [[Real<D>; 6]; 6] {
    // A literal (not `array::from_fn`): built in place, without moving
    // 36 hyper-dual numbers through a temporary.
    let z = Real::constant(0.0);
    [
        [a[(0, 0)], a[(0, 1)], a[(0, 2)], z, z, z],
        [a[(1, 0)], a[(1, 1)], a[(1, 2)], z, z, z],
        [a[(2, 0)], a[(2, 1)], a[(2, 2)], z, z, z],
        [z, z, z, b[(0, 0)], b[(0, 1)], b[(0, 2)]],
        [z, z, z, b[(1, 0)], b[(1, 1)], b[(1, 2)]],
        [z, z, z, b[(2, 0)], b[(2, 1)], b[(2, 2)]],
    ]
}

dmoc_core::problem! {
    /// The knifefish prey strike: an ellipsoid driven by body-frame forces and
    /// torques to a prescribed final configuration at least effort (spec §5).
    pub FishStrike {
        params { l1 = 4.105, l2 = 0.399, l3 = 0.851, pitch_limit_deg = 84.0 }
        derived {
            let body = Body::from_semi_axes([l1, l2, l3])?;
            m1 = body.effective_mass[0];
            m2 = body.effective_mass[1];
            m3 = body.effective_mass[2];
            j1 = body.effective_inertia[0];
            j2 = body.effective_inertia[1];
            j3 = body.effective_inertia[2];
            a1 = body.cost_scale[0];
            a2 = body.cost_scale[1];
            a3 = body.cost_scale[2];
            pitch_limit = pitch_limit_deg.to_radians();
        }
        coords { x, y, z, phi, theta, psi }
        controls { F1, F2, F3, T1, T2, T3 }
        // ANCHOR: mass_matrix
        mass_matrix {
            let r = euler_xyz(q.phi, q.theta, q.psi);
            let w = body_rate_map(q.theta, q.psi);
            block_diag(&congruence_diag(&r, [m1, m2, m3]), &congruence_diag(&w.transpose(), [j1, j2, j3]))
        }
        // ANCHOR_END: mass_matrix
        input_matrix {
            let r = euler_xyz(q.phi, q.theta, q.psi);
            let w = body_rate_map(q.theta, q.psi);
            block_diag(&r, &w.transpose())
        }
        cost {
            u.F1 * u.F1 + u.F2 * u.F2 + u.F3 * u.F3
                + (a1 * u.T1).square() + (a2 * u.T2).square() + (a3 * u.T3).square()
        }
        constraints { -pitch_limit <= q.theta <= pitch_limit }
        outputs {
            nose: {
                let r = euler_xyz(q.phi, q.theta, q.psi);
                [q.x + l1 * r[(0, 0)], q.y + l1 * r[(1, 0)], q.z + l1 * r[(2, 0)]]
            }
        }
        terminal { configuration = q, velocity = free }
        time { fixed }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dmoc_core::fd_check::{TestPoints, check_system, compare};
    use dmoc_core::jet::{Order, ScalarJet, VectorJet};
    use dmoc_core::rotation::vec3;
    use dmoc_core::system::{Problem, System};

    dmoc_core::problem! {
        /// The same fish, written as a general Lagrangian (A3): the generic derivative path.
        pub FishGeneral {
            params { l1 = 4.105, l2 = 0.399, l3 = 0.851 }
            derived {
                let body = Body::from_semi_axes([l1, l2, l3])?;
                m1 = body.effective_mass[0];
                m2 = body.effective_mass[1];
                m3 = body.effective_mass[2];
                j1 = body.effective_inertia[0];
                j2 = body.effective_inertia[1];
                j3 = body.effective_inertia[2];
            }
            coords { x, y, z, phi, theta, psi }
            controls { F1, F2, F3, T1, T2, T3 }
            lagrangian {
                let v = euler_xyz(q.phi, q.theta, q.psi).transpose() * vec3(qd.x, qd.y, qd.z);
                let w = body_rate_map(q.theta, q.psi) * vec3(qd.phi, qd.theta, qd.psi);
                0.5 * (m1 * v[0] * v[0] + m2 * v[1] * v[1] + m3 * v[2] * v[2])
                    + 0.5 * (j1 * w[0] * w[0] + j2 * w[1] * w[1] + j3 * w[2] * w[2])
            }
            forces {
                let f = euler_xyz(q.phi, q.theta, q.psi) * vec3(u.F1, u.F2, u.F3);
                let t = body_rate_map(q.theta, q.psi).transpose() * vec3(u.T1, u.T2, u.T3);
                x: f[0], y: f[1], z: f[2], phi: t[0], theta: t[1], psi: t[2]
            }
        }
    }

    #[test]
    fn fish_derivatives_are_exact() {
        let fish = FishStrike::with_params(&[]).unwrap();
        let bad = check_system(&fish, 4, 11, 1e-6);
        assert!(
            bad.is_empty(),
            "{} mismatches, first: {}",
            bad.len(),
            bad[0]
        );
    }

    #[test]
    fn structured_forms_agree_with_the_general_ones() {
        let fast = FishStrike::with_params(&[]).unwrap();
        let general = FishGeneral::with_params(&[]).unwrap();
        let mut rng = TestPoints::new(3);
        let mut bad = Vec::new();
        for _ in 0..10 {
            let y = rng.vector(12, -1.2, 1.2);
            let w = rng.vector(12, -1.0, 1.0);
            let (mut a, mut b) = (ScalarJet::new(12), ScalarJet::new(12));
            fast.lagrangian_jet(&y, Order::Hessian, Some(&w), &mut a);
            general.lagrangian_jet(&y, Order::Hessian, Some(&w), &mut b);
            compare("value", &[a.value], &[b.value], 1e-13, &mut bad);
            compare("gradient", &a.grad, &b.grad, 1e-13, &mut bad);
            compare("Hessian", &a.hess, &b.hess, 1e-13, &mut bad);
            compare("D³L[w]", &a.third, &b.third, 1e-12, &mut bad);
            let x = rng.vector(12, -1.2, 1.2);
            let (mut fa, mut fb) = (VectorJet::new(6, 12), VectorJet::new(6, 12));
            fast.forces_jet(&x, Order::Hessian, &mut fa);
            general.forces_jet(&x, Order::Hessian, &mut fb);
            compare("Q", &fa.value, &fb.value, 1e-13, &mut bad);
            compare("∂Q", &fa.jac, &fb.jac, 1e-13, &mut bad);
            compare("∂²Q", &fa.hess, &fb.hess, 1e-13, &mut bad);
        }
        assert!(
            bad.is_empty(),
            "{} mismatches, first: {}",
            bad.len(),
            bad[0]
        );
    }

    /// `Σ_i μ_i ∇²Q_i` from the input matrix's own contraction is bit for
    /// bit the contraction of its `n` Hessians (the default of
    /// `System::forces_jet_contracted`, which the general forces take).
    #[test]
    fn contracted_force_hessians_match_the_full_ones() {
        let fast = FishStrike::with_params(&[]).unwrap();
        let general = FishGeneral::with_params(&[]).unwrap();
        let mut rng = TestPoints::new(5);
        let mut bad = Vec::new();
        for trial in 0..10 {
            let x = rng.vector(12, -1.2, 1.2);
            let mut mu = rng.vector(6, -2.0, 2.0);
            if trial % 3 == 0 {
                mu[trial % 6] = 0.0;
            }
            let mut full = VectorJet::new(6, 12);
            fast.forces_jet(&x, Order::Hessian, &mut full);
            let mut expected = vec![0.0; 144];
            for (i, &m) in mu.iter().enumerate() {
                if m != 0.0 {
                    for (e, &h) in expected.iter_mut().zip(full.hess_block(i)) {
                        *e += m * h;
                    }
                }
            }
            let (mut jet, mut hess) = (VectorJet::new(6, 12), vec![0.0; 144]);
            fast.forces_jet_contracted(&x, &mu, &mut jet, &mut hess);
            assert_eq!(hess, expected, "trial {trial}: not the same bits");
            assert_eq!(jet.value, full.value);
            assert_eq!(jet.jac, full.jac);
            let (mut gjet, mut ghess) = (VectorJet::new(6, 12), vec![0.0; 144]);
            general.forces_jet_contracted(&x, &mu, &mut gjet, &mut ghess);
            compare("Σ μ_i ∇²Q_i", &hess, &ghess, 1e-13, &mut bad);
            compare("∂Q", &jet.jac, &gjet.jac, 1e-13, &mut bad);
        }
        assert!(
            bad.is_empty(),
            "{} mismatches, first: {}",
            bad.len(),
            bad[0]
        );
    }

    /// A stage's jets are reused from evaluation to evaluation, and so is
    /// the mass matrix's scratch, which every stage of a thread shares (its
    /// compact jet writes only the live entries): whatever was evaluated
    /// before, at any point and order, a stage gives the bits of a first
    /// evaluation in a fresh thread, in every part its order reports.
    #[test]
    fn a_stage_after_others_of_any_order_gives_the_bits_of_a_fresh_one() {
        use dmoc_core::discrete_lagrangian::StageJet;
        type Case = (
            Vec<f64>,
            Vec<f64>,
            f64,
            Option<(Vec<f64>, Vec<f64>)>,
            Order,
            bool,
        );
        let fish = FishStrike::with_params(&[]).unwrap();
        let mut rng = TestPoints::new(9);
        let orders = [
            (Order::Hessian, true, true),
            (Order::Value, false, false),
            (Order::Hessian, true, false),
            (Order::Gradient, false, true),
            (Order::Value, false, true),
            (Order::Hessian, false, false),
            (Order::Gradient, true, false),
        ];
        let cases: Vec<Case> = (0..3 * orders.len())
            .map(|i| {
                let (order, lam, with_h) = orders[i % orders.len()];
                let q0 = rng.vector(6, -1.2, 1.2);
                let q1 = rng.vector(6, -1.2, 1.2);
                let h = rng.uniform(0.01, 0.05);
                let lambda = lam.then(|| (rng.vector(6, -1.0, 1.0), rng.vector(6, -1.0, 1.0)));
                (q0, q1, h, lambda, order, with_h)
            })
            .collect();
        let run = |s: &mut StageJet, (q0, q1, h, lambda, order, with_h): &Case| {
            let lam = lambda.as_ref().map(|(a, b)| (&a[..], &b[..]));
            s.evaluate(&fish, q0, q1, *h, *order, lam, *with_h);
            let mut bits = vec![s.ld];
            bits.extend(s.d1.iter().chain(&s.d2));
            if *order != Order::Value || lambda.is_some() {
                bits.extend(&s.jac);
                if *with_h {
                    bits.extend(&s.jac_h);
                }
            }
            if lambda.is_some() {
                bits.extend(&s.hess);
                if *with_h {
                    bits.extend(s.hess_h.iter().chain([&s.hess_hh]));
                }
            }
            bits
        };
        let mut shared = StageJet::new(6);
        for (i, case) in cases.iter().enumerate() {
            let after_others = run(&mut shared, case);
            let fresh = std::thread::scope(|t| t.spawn(|| run(&mut StageJet::new(6), case)).join())
                .expect("the fresh evaluation");
            assert!(
                after_others
                    .iter()
                    .zip(&fresh)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "case {i} ({:?}, λ {}, with h {}): not the bits of a fresh evaluation",
                case.4,
                case.3.is_some(),
                case.5
            );
            assert_eq!(after_others.len(), fresh.len());
        }
    }

    /// With zero multipliers a stage and a node skip the third-order and
    /// contracted-Hessian jets: their values and Jacobians are those of the
    /// full path (here with multipliers of 1e-300, too small to change
    /// them), and their multiplier-weighted Hessians are exactly zero.
    #[test]
    fn zero_multipliers_give_the_full_paths_jacobians_and_a_zero_hessian() {
        use dmoc_core::discrete_lagrangian::StageJet;
        let fish = FishStrike::with_params(&[]).unwrap();
        let mut rng = TestPoints::new(13);
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        for trial in 0..6 {
            let (q0, q1) = (rng.vector(6, -1.2, 1.2), rng.vector(6, -1.2, 1.2));
            let h = rng.uniform(0.01, 0.05);
            let with_h = trial % 2 == 1;
            let zero = vec![0.0; 6];
            let tiny = vec![1e-300; 6];
            let (mut a, mut b) = (StageJet::new(6), StageJet::new(6));
            // `a` first holds a nonzero Hessian: the zero path must overwrite it.
            let (l0, l1) = (rng.vector(6, -1.0, 1.0), rng.vector(6, -1.0, 1.0));
            a.evaluate(&fish, &q0, &q1, h, Order::Gradient, Some((&l0, &l1)), true);
            a.evaluate(
                &fish,
                &q0,
                &q1,
                h,
                Order::Gradient,
                Some((&zero, &zero)),
                with_h,
            );
            b.evaluate(
                &fish,
                &q0,
                &q1,
                h,
                Order::Gradient,
                Some((&zero, &tiny)),
                with_h,
            );
            assert_eq!(a.ld.to_bits(), b.ld.to_bits(), "trial {trial}: L_d");
            assert!(
                same(&a.d1, &b.d1) && same(&a.d2, &b.d2),
                "trial {trial}: D1, D2"
            );
            assert!(same(&a.jac, &b.jac), "trial {trial}: the DEL Jacobian");
            assert!(!with_h || same(&a.jac_h, &b.jac_h), "trial {trial}: ∂/∂h");
            assert!(a.hess.iter().chain(&a.hess_h).all(|&v| v == 0.0) && a.hess_hh == 0.0);
            let b_max = b.hess.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(
                b_max > 0.0 && b_max < 1e-290,
                "trial {trial}: the tiny λ's Hessian {b_max:e}"
            );

            let x = rng.vector(12, -1.2, 1.2);
            let (mut fa, mut ha) = (VectorJet::new(6, 12), vec![0.0; 144]);
            fish.forces_jet_contracted(&x, &l0, &mut fa, &mut vec![0.0; 144]);
            let (mut fb, mut hb) = (VectorJet::new(6, 12), vec![0.0; 144]);
            fish.forces_jet_contracted(&x, &zero, &mut fa, &mut ha);
            fish.forces_jet_contracted(&x, &tiny, &mut fb, &mut hb);
            assert!(
                same(&fa.value, &fb.value) && same(&fa.jac, &fb.jac),
                "trial {trial}: ∂Q"
            );
            assert!(ha.iter().all(|&v| v == 0.0));
            assert!(
                hb.iter().any(|&v| v != 0.0),
                "trial {trial}: the tiny μ's Hessian"
            );
        }
    }

    #[test]
    fn derived_parameters_come_from_the_body() {
        let fish = FishStrike::with_params(&[("l1".into(), 5.0)]).unwrap();
        let body = Body::from_semi_axes([5.0, 0.399, 0.851]).unwrap();
        assert_eq!(fish.m1, body.effective_mass[0]);
        assert_eq!(fish.a3, body.cost_scale[2]);
        assert!((fish.pitch_limit - 84f64.to_radians()).abs() < 1e-15);
        let err = FishStrike::with_params(&[("l2".into(), -1.0)]).unwrap_err();
        assert!(err.to_string().contains("l2"), "{err}");
    }
}
