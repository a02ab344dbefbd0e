fn main() {}

dmoc::problem! {
    pub Pendulum {
        coords { theta }
        lagrangian { 0.5 * qd.theta * qd.theta + q.theta.cos() }
        outputs { tip: [q.theta.sin(), -q.theta.cos()] }
    }

    pub PendulumToNose = Pendulum {
        terminal { configuration = nose, velocity = free }
    }
}
