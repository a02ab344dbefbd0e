//! The double pendulum: two point masses on massless rods, driven by a
//! shoulder and an elbow torque.
//!
//! Both angles are absolute, measured from the downward vertical. The elbow
//! torque acts between the links, so its virtual work is `τ2 (δθ2 − δθ1)`.

dmoc_core::problem! {
    /// A double pendulum with shoulder and elbow torques.
    pub DoublePendulum {
        params { m1 = 1.0, m2 = 1.0, l1 = 1.0, l2 = 1.0, g = 9.81, tau_max = 10.0 }
        coords { theta1, theta2 }
        controls { tau1, tau2 }
        mass_matrix {
            let c = (q.theta1 - q.theta2).cos();
            [
                [(m1 + m2) * l1 * l1, m2 * l1 * l2 * c],
                [m2 * l1 * l2 * c, m2 * l2 * l2],
            ]
        }
        potential { -(m1 + m2) * g * l1 * q.theta1.cos() - m2 * g * l2 * q.theta2.cos() }
        forces { theta1: u.tau1 - u.tau2, theta2: u.tau2 }
        cost { u.tau1 * u.tau1 + u.tau2 * u.tau2 }
        constraints {
            -tau_max <= u.tau1 <= tau_max;
            -tau_max <= u.tau2 <= tau_max;
        }
        outputs {
            tip: [
                l1 * q.theta1.sin() + l2 * q.theta2.sin(),
                -l1 * q.theta1.cos() - l2 * q.theta2.cos(),
            ]
        }
    }
}
