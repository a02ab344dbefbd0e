fn main() {}

dmoc::problem! {
    pub Cart {
        coords { x }
        controls { f }
        lagrangian { 0.5 * qd.x * qd.x }
        forces { x: u.f }
        constraint { -1.0 <= u.f <= 1.0 }
    }
}
