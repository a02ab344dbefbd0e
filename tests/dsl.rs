//! The problem-file DSL as a user sees it: problem files written in a crate
//! that depends on `dmoc` alone, checked through the `System` and `Problem`
//! traits, and the compile errors of malformed files (`tests/ui`).

use dmoc::Real;
use dmoc::fd_check::check_system;
use dmoc::jet::{Order, ScalarJet, VectorJet};
use dmoc::system::{Interval, OutputInfo, TerminalConfiguration, TerminalVelocity, TimeMode};
use dmoc::{Problem, ProblemError, System};

/// A length that must be positive; used with `?` in a `derived` block.
fn positive(name: &str, value: f64) -> Result<f64, String> {
    if value > 0.0 {
        Ok(value)
    } else {
        Err(format!("the length `{name}` must be positive, got {value}"))
    }
}

// Each file that declares a system lives in its own module: the generated
// code defines a module-level helper type `__Lagrangian` per system, so two
// systems in one module (or in one `problem!` call) collide. Variants define
// no such type and may share their base's module.
mod oscillator {
    dmoc::problem! {
        /// A mass on a hardening spring, pushed by a force through a
        /// position-dependent actuator gain.
        pub Oscillator {
            params { m = 2.0, k = 8.0, eps = 0.5, rest = 1.0, f_max = 3.0, x_max = 2.0, v_max = 1.5 }
            derived {
                if m <= 0.0 || k <= 0.0 {
                    return Err(format!("mass and stiffness must be positive, got m = {m}, k = {k}").into());
                }
                omega = (k / m).sqrt();
                period = 2.0 * std::f64::consts::PI / omega;
            }
            coords { x }
            controls { f }
            lagrangian { 0.5 * m * qd.x * qd.x - 0.5 * k * q.x * q.x - 0.25 * eps * q.x.powi(4) }
            forces {
                let gain = 1.0 + 0.5 * q.x * q.x;
                x: gain * u.f
            }
            cost { u.f * u.f + omega * q.x * q.x }
            constraints {
                -f_max <= u.f <= f_max;
                q.x >= -x_max;
                q.x + 0.1 * u.f <= x_max;
            }
            midpoint_constraints { -v_max <= qd.x <= v_max }
            outputs {
                spring: 0.5 * k * q.x * q.x,
                mass_position: [rest + q.x, 0.0],
            }
        }

        /// The oscillator brought to a prescribed mass position in free time.
        pub OscillatorToPosition = Oscillator {
            terminal { configuration = mass_position, velocity = free }
            time { free }
        }
    }
}

mod arm {
    use super::positive;

    dmoc::problem! {
        /// A planar two-link arm (point masses at the link ends, angles from the
        /// horizontal, the elbow angle relative) driven by a shoulder torque and a
        /// force at the tip.
        pub Arm {
            params {
                m1 = 1.0, m2 = 0.5, l1 = 1.0, l2 = 0.8 * l1, g = 9.81,
                tau_max = 5.0, mu = 0.6, clearance = 0.1,
            }
            derived {
                let a = positive("l1", l1)?;
                let b = positive("l2", l2)?;
                reach = a + b;
                floor = clearance - reach;
            }
            coords { th1, th2 }
            controls { tau, fx, fy }
            mass_matrix {
                let c2 = q.th2.cos();
                let m12 = m2 * l2 * l2 + m2 * l1 * l2 * c2;
                [
                    [(m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2.0 * m2 * l1 * l2 * c2, m12],
                    [m12, m2 * l2 * l2],
                ]
            }
            potential { (m1 + m2) * g * l1 * q.th1.sin() + m2 * g * l2 * (q.th1 + q.th2).sin() }
            input_matrix {
                let (s1, c1) = q.th1.sin_cos();
                let (s12, c12) = (q.th1 + q.th2).sin_cos();
                [
                    [1.0, -l1 * s1 - l2 * s12, l1 * c1 + l2 * c12],
                    [0.0, -l2 * s12, l2 * c12],
                ]
            }
            cost { u.tau * u.tau + u.fx * u.fx + u.fy * u.fy }
            midpoint_cost { 0.01 * (qd.th1 * qd.th1 + qd.th2 * qd.th2) }
            // The shoulder torque, the elbow range, a friction cone at the tip,
            // and the tip above the floor.
            constraints {
                -tau_max <= u.tau <= tau_max;
                0.0 <= q.th2 <= 2.5;
                u.fx <= mu * u.fy;
                -mu * u.fy <= u.fx;
                l1 * q.th1.sin() + l2 * (q.th1 + q.th2).sin() >= floor;
            }
            midpoint_constraints {
                qd.th1 * qd.th1 + qd.th2 * qd.th2 <= 4.0;
                qd.th1 - qd.th2 >= -1.0;
            }
            outputs {
                tip: {
                    let a = q.th1 + q.th2;
                    [l1 * q.th1.cos() + l2 * a.cos(), l1 * q.th1.sin() + l2 * a.sin()]
                },
                elbow: [l1 * q.th1.cos(), l1 * q.th1.sin()]
            }
            terminal { configuration = tip, velocity = free }
            time { free }
        }

        /// The arm brought to rest at a prescribed configuration.
        pub ArmAtRest = Arm {
            terminal { configuration = q, velocity = fixed }
            time { fixed }
        }
    }
}

mod skewed {
    dmoc::problem! {
        /// A mass matrix written non-symmetrically and with structural zeros,
        /// and an input matrix with zeros: `½ q̇ᵀ M q̇` sees the symmetric part
        /// of `M` alone, and the engine reads its upper triangle and skips
        /// the zeros — the fast jets must still agree with the generic path.
        pub Skewed {
            params { k = 2.0 }
            coords { a, b, c }
            controls { f, g }
            mass_matrix {
                let s = q.a.sin();
                [
                    [2.0 + s * s, 0.3 * q.b.cos(), 0.0],
                    [0.1 * s, 1.5 + 0.2 * q.c.sin(), 0.0],
                    [0.0, 0.4 * q.a.cos() * q.b, 1.0 + 0.5 * q.c.cos() * q.c.cos()],
                ]
            }
            potential { k * (q.a * q.a + q.b * q.c) }
            input_matrix { [[1.0, 0.0], [0.0, 0.0], [q.a.cos(), q.b * q.c]] }
            cost { u.f * u.f + u.g * u.g }
        }
    }
}

use arm::{Arm, ArmAtRest, ArmControls, ArmCoords};
use oscillator::{Oscillator, OscillatorControls, OscillatorCoords, OscillatorToPosition};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
}

macro_rules! assert_close {
    ($a:expr, $b:expr) => {{
        let (a, b): (f64, f64) = ($a, $b);
        assert!(close(a, b), "{} = {a}, expected {b}", stringify!($a));
    }};
}

fn r(x: f64) -> Real<f64> {
    Real(x)
}

// ---- parameters ----

#[test]
fn defaults_and_derived_parameters() {
    let o = Oscillator::with_params(&[]).unwrap();
    assert_eq!(
        (o.m, o.k, o.eps, o.f_max, o.x_max),
        (2.0, 8.0, 0.5, 3.0, 2.0)
    );
    assert_close!(o.omega, 2.0);
    assert_close!(o.period, std::f64::consts::PI);
    let names: Vec<&str> = o.parameters().iter().map(|p| p.0).collect();
    assert_eq!(
        names,
        [
            "m", "k", "eps", "rest", "f_max", "x_max", "v_max", "omega", "period"
        ]
    );

    let a = Arm::with_params(&[]).unwrap();
    assert_close!(a.l2, 0.8);
    assert_close!(a.reach, 1.8);
    assert_close!(a.floor, 0.1 - 1.8);
}

#[test]
fn overrides_reach_defaults_that_depend_on_them_and_derived_values() {
    let o = Oscillator::with_params(&[("k".into(), 18.0)]).unwrap();
    assert_eq!(o.k, 18.0);
    assert_close!(o.omega, 3.0);
    // The last of repeated overrides wins.
    let o = Oscillator::with_params(&[("m".into(), 1.0), ("m".into(), 0.5)]).unwrap();
    assert_close!(o.omega, 4.0);

    // `l2 = 0.8 * l1` follows an overridden `l1` unless `l2` is given too.
    let a = Arm::with_params(&[("l1".into(), 2.0)]).unwrap();
    assert_close!(a.l2, 1.6);
    assert_close!(a.reach, 3.6);
    let a = Arm::with_params(&[("l1".into(), 2.0), ("l2".into(), 0.5)]).unwrap();
    assert_close!(a.l2, 0.5);
    assert_close!(a.reach, 2.5);

    // A variant builds its base from the same parameters.
    let v = ArmAtRest::with_params(&[("m2".into(), 3.0)]).unwrap();
    assert_eq!(v.m2, 3.0);
    assert_eq!(v.0, Arm::with_params(&[("m2".into(), 3.0)]).unwrap());
    assert_eq!(v.parameters(), v.0.parameters());
}

#[test]
fn unknown_and_non_finite_parameters_are_rejected() {
    let err = Oscillator::with_params(&[("kk".into(), 1.0)]).unwrap_err();
    assert_eq!(
        err,
        ProblemError::UnknownParameter {
            problem: "Oscillator",
            name: "kk".into(),
            known: "m, k, eps, rest, f_max, x_max, v_max".into(),
        }
    );
    assert!(err.to_string().contains("`kk`"), "{err}");
    // Derived values are not parameters a user may set.
    let err = Oscillator::with_params(&[("omega".into(), 1.0)]).unwrap_err();
    assert!(
        matches!(err, ProblemError::UnknownParameter { ref name, .. } if name == "omega"),
        "{err}"
    );

    let err = Oscillator::with_params(&[("m".into(), f64::NAN)]).unwrap_err();
    assert!(
        matches!(err, ProblemError::NotFinite { problem: "Oscillator", ref name, value }
            if name == "m" && value.is_nan()),
        "{err}"
    );
    let err = ArmAtRest::with_params(&[("g".into(), f64::INFINITY)]).unwrap_err();
    assert!(
        matches!(err, ProblemError::NotFinite { ref name, .. } if name == "g"),
        "{err}"
    );
}

#[test]
fn derived_blocks_reject_bad_parameters() {
    // `return Err(...)`.
    let err = Oscillator::with_params(&[("k".into(), -1.0)]).unwrap_err();
    assert_eq!(
        err,
        ProblemError::Derived {
            problem: "Oscillator",
            message: "mass and stiffness must be positive, got m = 2, k = -1".into(),
        }
    );
    assert_eq!(
        err.to_string(),
        "Oscillator: mass and stiffness must be positive, got m = 2, k = -1"
    );

    // `?` on a helper's error.
    let err = Arm::with_params(&[("l2".into(), 0.0)]).unwrap_err();
    assert_eq!(
        err,
        ProblemError::Derived {
            problem: "Arm",
            message: "the length `l2` must be positive, got 0".into(),
        }
    );
    // A derived default (`l2 = 0.8 * l1`) is checked as well, and so is a variant.
    let err = ArmAtRest::with_params(&[("l1".into(), -1.0)]).unwrap_err();
    assert!(err.to_string().contains("`l1` must be positive"), "{err}");
}

// ---- what a file declares ----

#[test]
fn info_of_a_lagrangian_file() {
    let o = Oscillator::with_params(&[]).unwrap();
    let info = o.info();
    assert_eq!(info.name, "Oscillator");
    assert!(
        info.doc.starts_with("A mass on a hardening spring"),
        "{}",
        info.doc
    );
    assert_eq!(info.coords, ["x"]);
    assert_eq!(info.controls, ["f"]);
    assert_eq!(
        info.params,
        ["m", "k", "eps", "rest", "f_max", "x_max", "v_max"]
    );
    assert_eq!(info.derived, ["omega", "period"]);
    // The simple bounds on `u.f` and `q.x` are not general constraints.
    assert_eq!(info.node_constraints, ["q.x + 0.1 * u.f <= x_max"]);
    assert_eq!(info.midpoint_constraints, ["-v_max <= qd.x <= v_max"]);
    assert_eq!(
        info.outputs,
        [
            OutputInfo {
                name: "spring",
                dim: 1
            },
            OutputInfo {
                name: "mass_position",
                dim: 2
            },
        ]
    );
    assert_eq!(info.output_index("mass_position"), Some(1));
    assert!(info.has_node_cost);
    assert!(!info.has_midpoint_cost);
    assert!(!info.mass_matrix_form);
    assert!(!info.input_matrix_form);
    assert_eq!(info.terminal, TerminalConfiguration::Any);
    assert_eq!(info.terminal_velocity, TerminalVelocity::Any);
    assert_eq!(info.time, TimeMode::Any);
    assert_eq!((info.nq(), info.nu()), (1, 1));
    assert_eq!(OscillatorCoords::<f64>::NAMES, ["x"]);
    assert_eq!(OscillatorControls::<f64>::NAMES, ["f"]);
}

#[test]
fn info_of_a_mass_matrix_file_and_its_variants() {
    let a = Arm::with_params(&[]).unwrap();
    let info = a.info();
    assert_eq!(info.name, "Arm");
    assert_eq!(info.coords, ["th1", "th2"]);
    assert_eq!(info.controls, ["tau", "fx", "fy"]);
    assert_eq!(info.derived, ["reach", "floor"]);
    assert_eq!(
        info.node_constraints,
        [
            "u.fx <= mu * u.fy",
            "-mu * u.fy <= u.fx",
            "l1 * q.th1.sin() + l2 * (q.th1 + q.th2).sin() >= floor",
        ]
    );
    assert_eq!(
        info.midpoint_constraints,
        [
            "qd.th1 * qd.th1 + qd.th2 * qd.th2 <= 4.0",
            "qd.th1 - qd.th2 >= -1.0"
        ]
    );
    assert_eq!(
        info.outputs,
        [
            OutputInfo {
                name: "tip",
                dim: 2
            },
            OutputInfo {
                name: "elbow",
                dim: 2
            },
        ]
    );
    assert!(info.has_node_cost && info.has_midpoint_cost);
    assert!(info.mass_matrix_form && info.input_matrix_form);
    assert_eq!(info.terminal, TerminalConfiguration::Output("tip"));
    assert_eq!(info.terminal_velocity, TerminalVelocity::Free);
    assert_eq!(info.time, TimeMode::Free);

    let v = ArmAtRest::with_params(&[]).unwrap();
    let vi = v.info();
    assert_eq!(vi.name, "ArmAtRest");
    assert_eq!(
        vi.doc,
        "The arm brought to rest at a prescribed configuration."
    );
    assert_eq!(vi.terminal, TerminalConfiguration::Coordinates);
    assert_eq!(vi.terminal_velocity, TerminalVelocity::Fixed);
    assert_eq!(vi.time, TimeMode::Fixed);
    // Everything else is the base's.
    assert_eq!(vi.coords, info.coords);
    assert_eq!(vi.controls, info.controls);
    assert_eq!(vi.params, info.params);
    assert_eq!(vi.node_constraints, info.node_constraints);
    assert_eq!(vi.outputs, info.outputs);
    assert!(vi.mass_matrix_form && vi.input_matrix_form);
    assert_eq!(ArmAtRest::INFO.name, "ArmAtRest");

    let w = OscillatorToPosition::with_params(&[]).unwrap();
    assert_eq!(
        w.info().terminal,
        TerminalConfiguration::Output("mass_position")
    );
    assert_eq!(w.info().terminal_velocity, TerminalVelocity::Free);
    assert_eq!(w.info().time, TimeMode::Free);
    assert_eq!(w.info().node_constraints, Oscillator::INFO.node_constraints);
}

#[test]
fn bounds() {
    let o = Oscillator::with_params(&[("x_max".into(), 1.5)]).unwrap();
    assert_eq!(
        o.coord_bounds(),
        [Interval {
            lo: -1.5,
            hi: f64::INFINITY
        }]
    );
    assert_eq!(o.control_bounds(), [Interval { lo: -3.0, hi: 3.0 }]);
    assert_eq!(
        o.node_constraint_bounds(),
        [Interval {
            lo: f64::NEG_INFINITY,
            hi: 1.5
        }]
    );
    assert_eq!(
        o.midpoint_constraint_bounds(),
        [Interval { lo: -1.5, hi: 1.5 }]
    );

    let a = Arm::with_params(&[("tau_max".into(), 2.0)]).unwrap();
    assert_eq!(
        a.coord_bounds(),
        [Interval::FREE, Interval { lo: 0.0, hi: 2.5 }]
    );
    assert_eq!(
        a.control_bounds(),
        [
            Interval { lo: -2.0, hi: 2.0 },
            Interval::FREE,
            Interval::FREE
        ]
    );
    let up_to_zero = Interval {
        lo: f64::NEG_INFINITY,
        hi: 0.0,
    };
    assert_eq!(
        a.node_constraint_bounds(),
        [
            up_to_zero,
            up_to_zero,
            Interval {
                lo: 0.1 - 1.8,
                hi: f64::INFINITY
            },
        ]
    );
    assert_eq!(
        a.midpoint_constraint_bounds(),
        [
            Interval {
                lo: f64::NEG_INFINITY,
                hi: 4.0
            },
            Interval {
                lo: -1.0,
                hi: f64::INFINITY
            },
        ]
    );
    let v = ArmAtRest::with_params(&[("tau_max".into(), 2.0)]).unwrap();
    assert_eq!(v.control_bounds(), a.control_bounds());
    assert_eq!(v.node_constraint_bounds(), a.node_constraint_bounds());
}

// ---- the generated functions ----

#[test]
fn named_functions_of_a_lagrangian_file() {
    let o = Oscillator::with_params(&[]).unwrap();
    let (x, v, f) = (0.3, -0.5, 1.2);
    let q = OscillatorCoords { x: r(x) };
    let qd = OscillatorCoords { x: r(v) };
    let u = OscillatorControls { f: r(f) };

    // L = ½ m v² − ½ k x² − ¼ ε x⁴ = 0.25 − 0.36 − 0.0010125.
    assert_close!(o.lagrangian(&q, &qd).re(), -0.1110125);
    // Q = (1 + ½ x²) f = 1.045 · 1.2.
    assert_close!(o.forces(&q, &u).x.re(), 1.254);
    // K = f² + ω x² = 1.44 + 2 · 0.09.
    assert_close!(o.cost(&q, &u).re(), 1.62);
    let spring = o.output_spring(&q);
    assert_close!(spring[0].re(), 0.36);
    let pos = o.output_mass_position(&q);
    assert_eq!(pos.map(|p| p.re()), [1.3, 0.0]);
    // The coordinate structs convert to and from arrays in declaration order.
    assert_eq!(q.to_array(), [r(x)]);
    assert_eq!(OscillatorCoords::from_slice(&[r(x)]), q);

    // The same through the `System` jets.
    let mut j = ScalarJet::new(2);
    o.lagrangian_jet(&[x, v], Order::Gradient, None, &mut j);
    assert_close!(j.value, -0.1110125);
    // ∂L/∂x = −k x − ε x³, ∂L/∂v = m v.
    assert_close!(j.grad[0], -8.0 * x - 0.5 * x * x * x);
    assert_close!(j.grad[1], 2.0 * v);
    o.node_cost_jet(&[x, f], Order::Hessian, &mut j);
    assert_close!(j.value, 1.62);
    assert_close!(j.grad[0], 2.0 * 2.0 * x);
    assert_close!(j.grad[1], 2.0 * f);
    assert_eq!(j.hess, [4.0, 0.0, 0.0, 2.0]);
    let mut c = VectorJet::new(1, 2);
    o.node_constraints_jet(&[x, f], Order::Gradient, &mut c);
    assert_close!(c.value[0], x + 0.1 * f);
    assert_close!(c.jac[0], 1.0);
    assert_close!(c.jac[1], 0.1);
    let mut p = VectorJet::new(2, 1);
    o.output_jet(1, &[x], Order::Gradient, &mut p);
    assert_eq!(p.value, [1.3, 0.0]);
    assert_eq!(p.jac, [1.0, 0.0]);
}

#[test]
fn named_functions_of_a_mass_matrix_file() {
    let a = Arm::with_params(&[]).unwrap();
    let (t1, t2, w1, w2) = (0.4, 0.7, 0.3, -0.6);
    let (tau, fx, fy) = (0.5, -0.2, 1.5);
    let q = ArmCoords {
        th1: r(t1),
        th2: r(t2),
    };
    let qd = ArmCoords {
        th1: r(w1),
        th2: r(w2),
    };
    let u = ArmControls {
        tau: r(tau),
        fx: r(fx),
        fy: r(fy),
    };
    let (m1, m2, l1, l2, g) = (1.0, 0.5, 1.0, 0.8, 9.81);

    // The tip and the elbow, and the Lagrangian from the point-mass velocities.
    let elbow = [l1 * t1.cos(), l1 * t1.sin()];
    let tip = [
        elbow[0] + l2 * (t1 + t2).cos(),
        elbow[1] + l2 * (t1 + t2).sin(),
    ];
    let v_elbow = [-l1 * t1.sin() * w1, l1 * t1.cos() * w1];
    let v_tip = [
        v_elbow[0] - l2 * (t1 + t2).sin() * (w1 + w2),
        v_elbow[1] + l2 * (t1 + t2).cos() * (w1 + w2),
    ];
    let kinetic = 0.5 * m1 * (v_elbow[0].powi(2) + v_elbow[1].powi(2))
        + 0.5 * m2 * (v_tip[0].powi(2) + v_tip[1].powi(2));
    let potential = m1 * g * elbow[1] + m2 * g * tip[1];
    assert_close!(a.potential(&q).re(), potential);
    assert_close!(a.lagrangian(&q, &qd).re(), kinetic - potential);
    let mm = a.mass_matrix(&q);
    assert_close!(mm[1][1].re(), m2 * l2 * l2);
    assert_close!(mm[0][1].re(), mm[1][0].re());

    // Q = Jᵀ F + (τ, 0) with J the Jacobian of the tip.
    let jac = [
        [-l1 * t1.sin() - l2 * (t1 + t2).sin(), -l2 * (t1 + t2).sin()],
        [l1 * t1.cos() + l2 * (t1 + t2).cos(), l2 * (t1 + t2).cos()],
    ];
    let forces = a.forces(&q, &u);
    assert_close!(forces.th1.re(), tau + jac[0][0] * fx + jac[1][0] * fy);
    assert_close!(forces.th2.re(), jac[0][1] * fx + jac[1][1] * fy);
    let b = a.input_matrix(&q);
    assert_eq!(b[0][0].re(), 1.0);
    assert_eq!(b[1][0].re(), 0.0);

    assert_close!(a.cost(&q, &u).re(), tau * tau + fx * fx + fy * fy);
    assert_close!(a.midpoint_cost(&q, &qd).re(), 0.01 * (w1 * w1 + w2 * w2));
    let out_tip = a.output_tip(&q);
    assert_close!(out_tip[0].re(), tip[0]);
    assert_close!(out_tip[1].re(), tip[1]);
    let out_elbow = a.output_elbow(&q);
    assert_close!(out_elbow[0].re(), elbow[0]);
    assert_close!(out_elbow[1].re(), elbow[1]);

    // Through the `System` jets, of the variant too.
    let v = ArmAtRest::with_params(&[]).unwrap();
    let mut j = ScalarJet::new(4);
    v.lagrangian_jet(&[t1, t2, w1, w2], Order::Value, None, &mut j);
    assert_close!(j.value, kinetic - potential);
    let mut c = VectorJet::new(3, 5);
    v.node_constraints_jet(&[t1, t2, tau, fx, fy], Order::Value, &mut c);
    assert_close!(c.value[0], fx - 0.6 * fy);
    assert_close!(c.value[1], -0.6 * fy - fx);
    assert_close!(c.value[2], tip[1]);
    let mut mc = VectorJet::new(2, 4);
    v.midpoint_constraints_jet(&[t1, t2, w1, w2], Order::Value, &mut mc);
    assert_close!(mc.value[0], w1 * w1 + w2 * w2);
    assert_close!(mc.value[1], w1 - w2);
}

#[test]
fn derivatives_are_exact() {
    let systems: [(&str, Box<dyn System>); 5] = [
        (
            "Oscillator",
            Box::new(Oscillator::with_params(&[]).unwrap()),
        ),
        (
            "OscillatorToPosition",
            Box::new(OscillatorToPosition::with_params(&[("eps".into(), 2.0)]).unwrap()),
        ),
        ("Arm", Box::new(Arm::with_params(&[]).unwrap())),
        ("ArmAtRest", Box::new(ArmAtRest::with_params(&[]).unwrap())),
        (
            "Skewed",
            Box::new(skewed::Skewed::with_params(&[]).unwrap()),
        ),
    ];
    for (seed, (name, sys)) in systems.iter().enumerate() {
        let bad = check_system(sys.as_ref(), 5, 17 + seed as u64, 1e-6);
        assert!(
            bad.is_empty(),
            "{name}: {} mismatches, first: {}",
            bad.len(),
            bad[0]
        );
    }
}

// ---- compile errors ----

#[test]
fn compile_errors() {
    let t = trybuild::TestCases::new();
    t.compile_fail("tests/ui/*.rs");
}
