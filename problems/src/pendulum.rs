//! The simple pendulum, swung up by a bounded torque.
//!
//! `θ` is measured from the hanging position, so `θ = π` is upright.

dmoc_core::problem! {
    /// A pendulum swung up by a bounded torque.
    pub Pendulum {
        params { m = 1.0, l = 1.0, g = 9.81, tau_max = 2.0 }
        coords { theta }
        controls { tau }
        lagrangian { 0.5 * m * l * l * qd.theta * qd.theta + m * g * l * q.theta.cos() }
        forces { theta: u.tau }
        cost { u.tau * u.tau }
        constraints { -tau_max <= u.tau <= tau_max }
        outputs { tip: [l * q.theta.sin(), -l * q.theta.cos()] }
    }
}
