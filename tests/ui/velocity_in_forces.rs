fn main() {}

dmoc::problem! {
    pub Damped {
        params { m = 1.0, k = 4.0, c = 0.2 }
        coords { x }
        controls { f }
        lagrangian { 0.5 * m * qd.x * qd.x - 0.5 * k * q.x * q.x }
        forces { x: u.f - c * qd.x }
    }
}
