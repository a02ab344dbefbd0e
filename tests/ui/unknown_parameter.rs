fn main() {}

dmoc::problem! {
    pub Spring {
        params { m = 1.0, k = 4.0 }
        coords { x }
        lagrangian { 0.5 * mm * qd.x * qd.x - 0.5 * k * q.x * q.x }
    }
}
