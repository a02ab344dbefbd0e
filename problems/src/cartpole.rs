//! The cart-pole: a cart on a bounded track with a pole (a point mass at the
//! end of a massless rod), swung up by a force on the cart.
//!
//! `θ` is measured from the hanging position, so `θ = π` is upright. The
//! defaults are those of Kelly's tutorial ("An introduction to trajectory
//! optimization", SIAM Review 2017): cart 1 kg, pole 0.3 kg, length 0.5 m.

dmoc_core::problem! {
    /// A cart-pole swung up by a bounded force on a bounded track.
    pub CartPole {
        params { mc = 1.0, mp = 0.3, l = 0.5, g = 9.81, u_max = 20.0, track = 2.0 }
        coords { x, theta }
        controls { force }
        mass_matrix {
            let c = q.theta.cos();
            [[mc + mp, mp * l * c], [mp * l * c, mp * l * l]]
        }
        potential { -mp * g * l * q.theta.cos() }
        forces { x: u.force }
        cost { u.force * u.force }
        constraints {
            -u_max <= u.force <= u_max;
            -track <= q.x <= track;
        }
        outputs { tip: [q.x + l * q.theta.sin(), -l * q.theta.cos()] }
    }
}
