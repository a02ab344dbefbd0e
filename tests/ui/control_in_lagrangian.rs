fn main() {}

dmoc::problem! {
    pub Pendulum {
        coords { theta }
        controls { tau }
        lagrangian { 0.5 * qd.theta * qd.theta + q.theta.cos() + u.tau * q.theta }
    }
}
