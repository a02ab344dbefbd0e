fn main() {}

dmoc::problem! {
    pub Planar {
        params { m = 1.0, g = 9.81 }
        coords { x, y }
        mass_matrix { [[m, 0.0], [0.0, m]] }
        potential { m * g * q.y + 0.1 * qd.x * qd.x }
    }
}
