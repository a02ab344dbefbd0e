fn main() {}

dmoc::problem! {
    pub Planar {
        params { m = 1.0 }
        coords { x, y }
        mass_matrix { [[m, 0.0], [0.0, m], [0.0, 0.0]] }
    }
}
