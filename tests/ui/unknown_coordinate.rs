fn main() {}

dmoc::problem! {
    pub Pendulum {
        params { m = 1.0, l = 1.0, g = 9.81 }
        coords { theta }
        lagrangian { 0.5 * m * l * l * qd.theta * qd.theta + m * g * l * q.thta.cos() }
    }
}
