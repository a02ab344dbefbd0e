//! Tests of the transcription against finite differences, on a system that
//! uses every feature of the DSL, in every variant (end velocity, time-free,
//! terminal outputs).

use crate::fd_check::{TestPoints, check_nlp};
use crate::nlp::Nlp;
use crate::system::Problem;

use super::{Dmoc, FreeTime, Guess, Spec, Units};

crate::problem! {
    /// A planar body on a spring with a pendulum arm: midpoint cost and
    /// constraints, node constraints and an output.
    pub Everything {
        params { m = 1.3, k = 2.0, l = 0.7, g = 9.81 }
        coords { x, theta }
        controls { f, tau }
        lagrangian {
            0.5 * (m + 0.5) * qd.x * qd.x + 0.5 * m * l * l * qd.theta * qd.theta
                + m * l * qd.x * qd.theta * q.theta.cos()
                - 0.5 * k * q.x * q.x + m * g * l * q.theta.cos()
        }
        forces { x: u.f * (1.0 + 0.1 * q.theta.sin()), theta: u.tau - 0.2 * u.f * q.x }
        cost { u.f * u.f + 2.0 * u.tau * u.tau + 0.1 * q.x * q.x * u.tau * u.tau }
        midpoint_cost { 0.3 * qd.x * qd.x * q.theta.cos() + 0.05 * qd.theta.powi(4) }
        constraints {
            -5.0 <= u.f <= 5.0;
            q.x * q.x + u.tau * q.theta <= 4.0;
        }
        midpoint_constraints { qd.x * qd.theta.cos() <= 10.0 }
        outputs { tip: [q.x + l * q.theta.sin(), -l * q.theta.cos()] }
    }
}

fn spec(end_velocity: bool, free: bool, output: bool) -> Spec {
    Spec {
        nodes: 6,
        duration: 1.2,
        free_time: free.then_some(FreeTime {
            min_duration: 0.5,
            max_duration: 2.0,
            weight: 3.0,
        }),
        start_q: vec![0.1, 0.2],
        start_qdot: vec![0.3, -0.4],
        end_q: if output {
            vec![None, None]
        } else {
            vec![Some(1.0), Some(2.5)]
        },
        end_qdot: if end_velocity {
            vec![Some(0.0), None]
        } else {
            vec![None, None]
        },
        end_outputs: if output {
            vec![("tip".into(), vec![1.0, 0.3])]
        } else {
            Vec::new()
        },
        fixed_controls: vec![None, None],
        units: None,
    }
}

#[test]
fn every_variant_has_exact_nlp_derivatives() {
    let sys = Everything::with_params(&[]).unwrap();
    let mut rng = TestPoints::new(5);
    for &(ev, ft, out) in &[
        (false, false, false),
        (true, false, false),
        (false, true, false),
        (true, true, true),
        (false, false, true),
    ] {
        let mut nlp = Dmoc::new(&sys, spec(ev, ft, out)).unwrap();
        let mut x = nlp.guess(Guess::Quadratic, None);
        for v in x.iter_mut() {
            *v += rng.uniform(-0.3, 0.3);
        }
        if let Some(h) = nlp.layout().h() {
            x[h] = 0.27;
        }
        let lambda = rng.vector(nlp.num_constraints(), -2.0, 2.0);
        let bad = check_nlp(&mut nlp, &x, 0.7, &lambda, 1e-6);
        assert!(
            bad.is_empty(),
            "variant (end velocity {ev}, free time {ft}, output {out}): {} mismatches, first {}",
            bad.len(),
            bad[0]
        );
    }
}

#[test]
fn only_a_free_step_gives_its_units_and_the_objective_gradient_cap() {
    let sys = Everything::with_params(&[]).unwrap();
    let fixed = Dmoc::new(&sys, spec(false, false, false)).unwrap();
    assert_eq!(fixed.variable_scales(), None);
    assert_eq!(fixed.objective_max_gradient(), None);
    let free = Dmoc::new(&sys, spec(false, true, false)).unwrap();
    let h = free.layout().h().expect("a free step");
    let scales = free.variable_scales().expect("the free step's units");
    // h in units of its nominal value T / (N − 1), every other variable in its own.
    assert_eq!(scales[h], 1.2 / 5.0);
    assert!(scales.iter().enumerate().all(|(j, &s)| j == h || s == 1.0));
    assert_eq!(
        free.objective_max_gradient(),
        Some(super::dmoc::FREE_STEP_OBJECTIVE_MAX_GRADIENT)
    );
}

fn units() -> Units {
    Units {
        time: 0.5,
        coordinates: vec![2.0, 1.0],
        controls: vec![3.0, 5.0],
        energy: 7.0,
        objective: 11.0,
        outputs: vec![("tip".to_string(), 2.0)],
        node_constraints: vec![13.0],
        midpoint_constraints: vec![17.0],
    }
}

#[test]
fn every_row_and_variable_gets_the_unit_of_its_kind() {
    let sys = Everything::with_params(&[]).unwrap();
    let mut s = spec(true, true, true);
    s.units = Some(units());
    let nlp = Dmoc::new(&sys, s).unwrap();
    let u = nlp.nlp_units().expect("units");
    let l = nlp.layout();
    assert_eq!(u.objective, 11.0);
    for k in 0..l.nodes {
        assert_eq!(
            l.q(k).map(|j| u.variables[j]).collect::<Vec<_>>(),
            [2.0, 1.0]
        );
        assert_eq!(
            l.u(k).map(|j| u.variables[j]).collect::<Vec<_>>(),
            [3.0, 5.0]
        );
        // DEL rows are momenta: energy · time / coordinate (with the end
        // velocity prescribed, at the last node too).
        let del = l.del_rows(k).expect("DEL rows at every node");
        assert_eq!(
            del.map(|i| u.constraints[i]).collect::<Vec<_>>(),
            [1.75, 3.5]
        );
        assert_eq!(
            l.node_constraint_rows(k)
                .map(|i| u.constraints[i])
                .collect::<Vec<_>>(),
            [13.0]
        );
        if k + 1 < l.nodes {
            assert_eq!(
                l.midpoint_constraint_rows(k)
                    .map(|i| u.constraints[i])
                    .collect::<Vec<_>>(),
                [17.0]
            );
        }
    }
    let v = l.end_velocity().expect("q̇_F variables");
    assert_eq!(v.map(|j| u.variables[j]).collect::<Vec<_>>(), [4.0, 2.0]);
    assert_eq!(u.variables[l.h().expect("free step")], 0.5);
    // Both rows of the output `tip` in its unit.
    assert_eq!(
        l.output_rows()
            .map(|i| u.constraints[i])
            .collect::<Vec<_>>(),
        [2.0, 2.0]
    );
    // h keeps its nominal magnitude T / (N − 1); every other variable is at
    // its unit, which the solver sees as 1.
    let scales = nlp.variable_scales().expect("a free step");
    for (j, s) in scales.iter().enumerate() {
        let want = if Some(j) == l.h() {
            1.2 / 5.0
        } else {
            u.variables[j]
        };
        assert_eq!(*s, want, "variable {j}");
    }
    let mut plain = spec(true, true, true);
    plain.units = None;
    assert_eq!(Dmoc::new(&sys, plain).unwrap().nlp_units(), None);
}

#[test]
fn units_of_the_wrong_number_or_not_positive_are_errors_naming_them() {
    let sys = Everything::with_params(&[]).unwrap();
    let err = |edit: &dyn Fn(&mut Units)| {
        let mut s = spec(false, false, true);
        let mut u = units();
        edit(&mut u);
        s.units = Some(u);
        Dmoc::new(&sys, s).map(|_| ()).unwrap_err().to_string()
    };
    assert!(err(&|u| u.coordinates.pop().map(|_| ()).unwrap_or(())).contains("coordinate units"));
    assert!(err(&|u| u.outputs.push(("nose".into(), 1.0))).contains("no output `nose`"));
    // A unit for an output the spec does not prescribe is no error.
    let mut s = spec(false, false, false);
    s.units = Some(units());
    assert!(Dmoc::new(&sys, s).unwrap().nlp_units().is_some());
    assert!(err(&|u| u.midpoint_constraints.clear()).contains("midpoint constraint units"));
    let zero = err(&|u| u.controls[1] = 0.0);
    assert!(zero.contains("control 1 unit must be positive"), "{zero}");
    let nan = err(&|u| u.energy = f64::NAN);
    assert!(nan.contains("energy unit"), "{nan}");
    assert!(err(&|u| u.time = -1.0).contains("time unit"));
}

#[test]
fn inconsistent_data_are_errors_naming_the_problem() {
    let sys = Everything::with_params(&[]).unwrap();
    let mut s = spec(false, false, false);
    s.start_q = vec![0.0];
    assert!(
        Dmoc::new(&sys, s)
            .unwrap_err()
            .to_string()
            .contains("start q")
    );
    let mut s = spec(false, false, false);
    s.nodes = 1;
    assert!(Dmoc::new(&sys, s).is_err());
    let mut s = spec(false, false, false);
    s.start_qdot[1] = f64::NAN;
    assert!(
        Dmoc::new(&sys, s)
            .unwrap_err()
            .to_string()
            .contains("theta")
    );
    let mut s = spec(false, false, false);
    s.end_outputs = vec![("nose".into(), vec![0.0])];
    assert!(
        Dmoc::new(&sys, s)
            .unwrap_err()
            .to_string()
            .contains("no output `nose`")
    );
    let mut s = spec(false, true, false);
    s.duration = 3.0;
    assert!(
        Dmoc::new(&sys, s)
            .unwrap_err()
            .to_string()
            .contains("outside the duration bounds")
    );
}

#[test]
fn hessian_multipliers_of_the_wrong_length_are_an_error_naming_both_lengths() {
    let sys = Everything::with_params(&[]).unwrap();
    let mut nlp = Dmoc::new(&sys, spec(false, false, false)).unwrap();
    let x = nlp.guess(Guess::Linear, None);
    let m = nlp.num_constraints();
    let mut hess = vec![0.0; nlp.structure().hessian_len()];
    let lambda = vec![1.0; m - 1];
    let err = nlp
        .eval(
            &x,
            crate::nlp::Request {
                hessian: Some((1.0, &lambda, &mut hess)),
                ..Default::default()
            },
        )
        .unwrap_err()
        .to_string();
    assert!(
        err.contains(&format!("expected {m} constraint multipliers"))
            && err.contains(&format!("got {}", m - 1)),
        "{err}"
    );
}
