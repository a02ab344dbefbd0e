fn main() {}

dmoc::problem! {
    pub Pendulum {
        params { tau_max = 2.0 }
        coords { theta }
        controls { tau }
        lagrangian { 0.5 * qd.theta * qd.theta + q.theta.cos() }
        forces { theta: u.tau }
        constraints { u.tau * u.tau - tau_max * tau_max }
    }
}
