//! The variants of the fish strike (spec §5), each a problem file that
//! reuses the strike's body, Lagrangian, forces, cost and pitch bound and
//! changes only what the variant is about.

use super::strike::FishStrike;

dmoc_core::problem! {
    /// The strike with a prescribed final velocity via (A15) (paper §3.3).
    pub FishFixedVelocity = FishStrike {
        terminal { configuration = q, velocity = fixed }
    }
}

dmoc_core::problem! {
    /// Head-only terminal: only the nose `b + R (l1, 0, 0)ᵀ` is prescribed at
    /// capture, the orientation is free; the final velocity free or prescribed
    /// (paper §4.1 future work).
    pub FishHeadOnly = FishStrike {
        terminal { configuration = nose, velocity = any }
    }
}

dmoc_core::problem! {
    /// Time-free: the step `h` is an unknown with `T_min ≤ (N−1) h ≤ T_max`,
    /// and the objective is `C_d + w_T (N−1) h` (paper §4.5).
    pub FishTimeFree = FishStrike {
        time { free }
    }
}
