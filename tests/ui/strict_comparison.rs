fn main() {}

dmoc::problem! {
    pub Cart {
        coords { x }
        controls { f }
        lagrangian { 0.5 * qd.x * qd.x }
        forces { x: u.f }
        constraints { q.x + 0.1 * u.f < 2.0 }
    }
}
