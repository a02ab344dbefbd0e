fn main() {}

dmoc::problem! {
    pub Cart {
        coords { x }
        controls { f }
        lagrangian { 0.5 * qd.x * qd.x }
        forces { x: u.f }
        cost { u.f * u.f + qd.x * qd.x }
    }
}
