fn main() {}

dmoc::problem! {
    pub Cart {
        coords { x }
        controls { f }
        lagrangian { 0.5 * qd.x * qd.x }
        forces { x: u.f }
        midpoint_constraints { qd.x * u.f <= 1.0 }
    }
}
