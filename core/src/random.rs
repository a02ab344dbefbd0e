//! A small deterministic pseudo-random generator (xorshift64*), for test
//! points and for the seeded starts of a multistart.
//!
//! The same seed gives the same sequence on every platform and in every
//! version of dmoc, so a run with random starts can be reproduced from its
//! command line. What does not live here: anything statistical (the
//! generator is good enough to scatter starts, not to estimate).

/// A deterministic generator (xorshift64*).
#[derive(Clone, Debug)]
pub struct Xorshift(u64);

impl Xorshift {
    /// A generator with the given seed.
    pub fn new(seed: u64) -> Self {
        Xorshift(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    /// A number uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let r = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        lo + (hi - lo) * (r as f64 / (1u64 << 53) as f64)
    }
    /// A vector of `n` numbers uniform in `[lo, hi)`.
    pub fn vector(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.uniform(lo, hi)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seed_gives_a_fixed_sequence_inside_the_interval() {
        let (mut a, mut b) = (Xorshift::new(7), Xorshift::new(7));
        let xs = a.vector(1000, -2.0, 3.0);
        assert_eq!(xs, b.vector(1000, -2.0, 3.0));
        assert!(xs.iter().all(|&x| (-2.0..3.0).contains(&x)));
        // Spread over the interval: every fifth of it is hit.
        for k in 0..5 {
            let lo = -2.0 + k as f64;
            assert!(
                xs.iter().any(|&x| x >= lo && x < lo + 1.0),
                "no draw in [{lo}, {})",
                lo + 1.0
            );
        }
        assert_ne!(xs, Xorshift::new(8).vector(1000, -2.0, 3.0));
    }
}
