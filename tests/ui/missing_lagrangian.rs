fn main() {}

dmoc::problem! {
    pub Cart {
        coords { x }
        controls { f }
        forces { x: u.f }
        cost { u.f * u.f }
    }
}
