fn main() {}

dmoc::problem! {
    pub Cart {
        params { f_max = 1.0 }
        coords { x }
        controls { f }
        lagrangian { 0.5 * qd.x * qd.x }
        forces { x: u.f }
        constraints { f_max >= 0.0 }
    }
}
