fn main() {}

dmoc::problem! {
    pub Planar {
        coords { x, y, x }
        lagrangian { 0.5 * (qd.x * qd.x + qd.y * qd.y) }
    }
}
