fn main() {}

dmoc::problem! {
    pub Cart {
        coords { x }
        lagrangian { 0.5 * qd.x * qd.x }
        mass_matrix { [[1.0]] }
    }
}
