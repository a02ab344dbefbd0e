//! Several working sets solved with one KKT factorization: the bordered
//! system and its Schur complement (Gill, Murray, Saunders & Wright, "A
//! Schur-complement method for sparse quadratic programming", 1990).
//!
//! The primal active-set solve of [`super::step`] changes the working set
//! one member at a time. `K_W`, the KKT matrix of a changed set `W`, differs
//! from the factored `K₀` only in the rows and columns of the changed
//! indices, so `K_W X = R` is solved through the bordered system
//!
//! ```text
//! [ K₀  U ] [x]   [b]        S = Z − Uᵀ K₀⁻¹ U      (the Schur complement)
//! [ Uᵀ  Z ] [y] = [c]        S y = c − Uᵀ K₀⁻¹ b,   x = K₀⁻¹ (b − U y)
//! ```
//!
//! with one border column per changed index `i`:
//!
//! - **pin** (active in `K₀`, pinned in `W`: a bound joins, an inequality
//!   row leaves): `u = e_i`, border row `x_i = 0`; row `i` of `K₀` is
//!   absorbed by `y_i`, and `X_i = R_i / K_W[i, i]` afterwards;
//! - **unpin** (pinned in `K₀`, active in `W`): `u` is column `i` of the
//!   unpinned matrix over the rows active in `K₀`, `Z` holds its entries
//!   among the unpinned indices and its regularized diagonal; row `i` of `K₀`
//!   keeps its dummy `x_i = 0`, and `X_i = y_i`.
//!
//! By Haynsworth's inertia additivity `In(bordered) = In(K₀) + In(S)`, and the
//! bordered matrix is congruent to `K_W` plus one `(+, −)` pair per border:
//! `K_W` has the inertia `(n, m, 0)` of a step the inertia control accepts
//! exactly when `S` has one positive eigenvalue per unpinned variable and
//! pinned row, and one negative per pinned variable and unpinned row. Each
//! new border costs a refined solve with `K₀` (for `K₀⁻¹ u`) and each
//! working set two solves and a product with `K₀` (one refinement step),
//! instead of a factorization: on a head-only strike at N = 320, whose
//! pitch bound's active stretch moves along the horizon one node per
//! change, a solve from the straight line took 60 iterations in 2.2 s
//! instead of 131 in 10 s (BENCHMARKS.md, "Bordered working-set changes").
//!
//! What does not live here: which working sets to try (see [`super::step`])
//! and the factorization itself (see [`super::kkt`]).

use nalgebra::{DMatrix, SymmetricEigen};

use super::kkt::{Kkt, RowRole};

/// The most borders one factorization carries before the next working set is
/// factored afresh (the Schur complement is dense and decomposed per solve).
pub const MAX_BORDERS: usize = 16;

/// The smallest `|eigenvalue| / max |eigenvalue|` of `S` trusted: below it
/// the working set is factored afresh, where the inertia control decides.
const SINGULAR: f64 = 1e-10;

/// Sparse entries `(row, value)` of a column.
type Entries = Vec<(usize, f64)>;

/// One changed index of the working set.
#[derive(Clone, Debug)]
struct Border {
    /// The row/column of `K`.
    index: usize,
    /// Pinned in `W` (active in `K₀`), or the reverse.
    pin: bool,
    /// `u` off the diagonal, over rows active in `K₀` (unpins only).
    u: Entries,
    /// The rest of the unpinned column, over rows pinned in `K₀`: `Z`'s
    /// entries with other unpinned indices (unpins only).
    z: Entries,
    /// The regularized diagonal of the unpinned column (unpins only).
    diagonal: f64,
    /// `K₀⁻¹ u`.
    w: Vec<f64>,
}

/// The factored working set `K₀` and the borders of the changes since.
#[derive(Clone, Debug)]
pub struct Bordered {
    /// The row roles of `K₀`.
    base: Vec<RowRole>,
    /// Number of variables.
    n: usize,
    /// The `δ_w` `K₀` was factored with.
    delta_w: f64,
    borders: Vec<Border>,
}

impl Bordered {
    /// The changes against the working set `kkt` has just factored with
    /// `delta_w`; `None` if it is not factored or carries `δ_c` (dependent
    /// rows: every set is then left to the inertia control).
    pub fn new(kkt: &Kkt, delta_w: f64) -> Option<Self> {
        (kkt.is_factored() && kkt.delta_c() == 0.0).then(|| Bordered {
            base: kkt.roles().to_vec(),
            n: kkt.pattern().n,
            delta_w,
            borders: Vec::new(),
        })
    }

    /// The `δ_w` every solve of these borders carries.
    pub fn delta_w(&self) -> f64 {
        self.delta_w
    }

    /// Solves `K_W X = R` in place for the working set with row roles
    /// `roles` (`rhs` as for a factorization of `K_W`: the prescribed steps
    /// of pinned variables and zero multipliers of rows outside the set), with
    /// one step of iterative refinement on the bordered system. `false`,
    /// with `rhs` untouched, when the set needs a factorization of its own:
    /// too many changes, a nearly singular Schur complement, or an inertia
    /// that asks for more regularization.
    pub fn solve(&mut self, kkt: &mut Kkt, roles: &[RowRole], rhs: &mut [f64]) -> bool {
        if !kkt.is_factored() || kkt.roles() != self.base.as_slice() {
            return false;
        }
        if !self.update(kkt, roles) {
            return false;
        }
        let k = self.borders.len();
        if k == 0 {
            kkt.solve(rhs, 1);
            return true;
        }
        let Some(schur) = self.schur() else {
            return false;
        };
        let dim = rhs.len();
        // b: R on the rows of K₀, the dummies of unpinned indices 0; c: 0 on
        // the pins, R on the unpinned rows.
        let mut b = rhs.to_vec();
        let mut c = vec![0.0; k];
        for (t, br) in self.borders.iter().enumerate() {
            if !br.pin {
                c[t] = rhs[br.index];
                b[br.index] = 0.0;
            }
        }
        let (mut x, mut y) = self.solve_bordered(kkt, &schur, &b, &c);
        // One refinement step: r = [b; c] − bordered · [x; y].
        let mut kx = vec![0.0; dim];
        kkt.multiply(&x, &mut kx);
        let mut rb: Vec<f64> = b.iter().zip(&kx).map(|(bi, ki)| bi - ki).collect();
        let mut rc = c.clone();
        self.border_products(&x, &y, &mut rb, &mut rc);
        let (dx, dy) = self.solve_bordered(kkt, &schur, &rb, &rc);
        for (a, d) in x.iter_mut().zip(&dx) {
            *a += d;
        }
        for (a, d) in y.iter_mut().zip(&dy) {
            *a += d;
        }
        if x.iter().chain(&y).any(|v| !v.is_finite()) {
            return false;
        }
        // X: x, the unpinned values y, the pinned prescriptions R_i / K_W[i, i].
        for (t, br) in self.borders.iter().enumerate() {
            if br.pin {
                x[br.index] = if br.index < self.n {
                    rhs[br.index]
                } else {
                    -rhs[br.index]
                };
            } else {
                x[br.index] = y[t];
            }
        }
        rhs.copy_from_slice(&x);
        true
    }

    /// Brings the borders to the changes of `roles` against `K₀`: borders of
    /// indices back in their `K₀` role leave, new changes join (one solve
    /// each). `false` if there are more than [`MAX_BORDERS`].
    fn update(&mut self, kkt: &mut Kkt, roles: &[RowRole]) -> bool {
        let base = &self.base;
        self.borders.retain(|br| roles[br.index] != base[br.index]);
        let changed: Vec<usize> = (0..roles.len())
            .filter(|&i| roles[i] != self.base[i])
            .collect();
        if changed.len() > MAX_BORDERS {
            return false;
        }
        let dim = roles.len();
        let mut column = Vec::new();
        for i in changed {
            if self.borders.iter().any(|br| br.index == i) {
                continue;
            }
            let pin = roles[i] == RowRole::Pinned;
            let mut w = vec![0.0; dim];
            let (u, z, diagonal) = if pin {
                w[i] = 1.0;
                (Vec::new(), Vec::new(), 0.0)
            } else {
                let diagonal = kkt.unpinned_column(i, &mut column);
                let (u, z): (Entries, Entries) = column
                    .iter()
                    .filter(|&&(_, v)| v != 0.0)
                    .partition(|&&(j, _)| self.base[j] == RowRole::Active);
                for &(j, v) in &u {
                    w[j] = v;
                }
                let reg = if i < self.n { self.delta_w } else { 0.0 };
                (u, z, diagonal + reg)
            };
            kkt.solve(&mut w, 1);
            self.borders.push(Border {
                index: i,
                pin,
                u,
                z,
                diagonal,
                w,
            });
        }
        true
    }

    /// `S = Z − Uᵀ K₀⁻¹ U`, decomposed, if its inertia is what `K_W` needs
    /// and it is not nearly singular.
    fn schur(&self) -> Option<SymmetricEigen<f64, nalgebra::Dyn>> {
        let k = self.borders.len();
        let n = self.n;
        let mut s = DMatrix::<f64>::zeros(k, k);
        for (a, ba) in self.borders.iter().enumerate() {
            for (b, bb) in self.borders.iter().enumerate().skip(a) {
                // uₐᵀ K₀⁻¹ u_b
                let uw = if ba.pin {
                    bb.w[ba.index]
                } else {
                    ba.u.iter().map(|&(j, v)| v * bb.w[j]).sum()
                };
                let z = match (ba.pin, bb.pin) {
                    (false, false) if a == b => ba.diagonal,
                    (false, false) => z_entry(ba, bb),
                    _ => 0.0,
                };
                s[(a, b)] = z - uw;
                s[(b, a)] = z - uw;
            }
        }
        let eig = SymmetricEigen::try_new(s, f64::EPSILON, 200)?;
        let largest = eig.eigenvalues.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if !largest.is_finite() || largest == 0.0 {
            return None;
        }
        let (mut positive, mut negative) = (0, 0);
        for &l in eig.eigenvalues.iter() {
            if l.abs() <= SINGULAR * largest {
                return None;
            }
            if l > 0.0 {
                positive += 1;
            } else {
                negative += 1;
            }
        }
        // One + per unpinned variable and pinned row, one − per pinned variable and unpinned row.
        let wanted = self
            .borders
            .iter()
            .filter(|br| br.pin == (br.index >= n))
            .count();
        (positive == wanted && negative == k - wanted).then_some(eig)
    }

    /// `[x; y]` of the bordered system for right-hand side `[b; c]`.
    fn solve_bordered(
        &self,
        kkt: &mut Kkt,
        schur: &SymmetricEigen<f64, nalgebra::Dyn>,
        b: &[f64],
        c: &[f64],
    ) -> (Vec<f64>, Vec<f64>) {
        let mut v = b.to_vec();
        kkt.solve(&mut v, 0);
        // S y = c − Uᵀ v
        let r: Vec<f64> = self
            .borders
            .iter()
            .zip(c)
            .map(|(br, ci)| ci - self.u_dot(br, &v))
            .collect();
        let q = &schur.eigenvectors;
        let qr = q.transpose() * nalgebra::DVector::from_vec(r);
        let scaled = qr.component_div(&schur.eigenvalues);
        let y = (q * scaled).as_slice().to_vec();
        for (br, yt) in self.borders.iter().zip(&y) {
            for (vi, wi) in v.iter_mut().zip(&br.w) {
                *vi -= wi * yt;
            }
        }
        (v, y)
    }

    /// `uᵀ v` of one border.
    fn u_dot(&self, br: &Border, v: &[f64]) -> f64 {
        if br.pin {
            v[br.index]
        } else {
            br.u.iter().map(|&(j, uj)| uj * v[j]).sum()
        }
    }

    /// Subtracts the border terms of the bordered product from `[rb; rc]`:
    /// `rb −= U y`, `rc −= Uᵀ x + Z y`.
    fn border_products(&self, x: &[f64], y: &[f64], rb: &mut [f64], rc: &mut [f64]) {
        for (t, br) in self.borders.iter().enumerate() {
            if br.pin {
                rb[br.index] -= y[t];
            } else {
                for &(j, uj) in &br.u {
                    rb[j] -= uj * y[t];
                }
            }
            rc[t] -= self.u_dot(br, x);
        }
        for (a, ba) in self.borders.iter().enumerate() {
            if ba.pin {
                continue;
            }
            for (b, bb) in self.borders.iter().enumerate() {
                if bb.pin {
                    continue;
                }
                let z = if a == b { ba.diagonal } else { z_entry(ba, bb) };
                rc[a] -= z * y[b];
            }
        }
    }
}

/// `Z`'s entry between two unpinned indices: the unpinned matrix's entry.
fn z_entry(a: &Border, b: &Border) -> f64 {
    a.z.iter()
        .find(|&&(j, _)| j == b.index)
        .map_or(0.0, |&(_, v)| v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fd_check::TestPoints;
    use crate::nlp::{JacobianBlock, Structure};
    use crate::sqp::kkt::InertiaSettings;

    const N: usize = 8;
    const M: usize = 3;

    /// A dense `N × N` Hessian (`A Aᵀ + shift I`) and `M` dense rows.
    fn problem(rng: &mut TestPoints, shift: f64) -> (Structure, Vec<f64>, Vec<f64>) {
        let structure = Structure {
            jacobian: vec![JacobianBlock {
                row0: 0,
                rows: M,
                cols: (0..N).collect(),
            }],
            hessian: vec![(0..N).collect()],
        };
        let a = rng.vector(N * N, -1.0, 1.0);
        let mut hess = vec![0.0; N * N];
        for i in 0..N {
            for j in 0..N {
                hess[i * N + j] = (0..N).map(|k| a[i * N + k] * a[j * N + k]).sum::<f64>()
                    + if i == j { shift } else { 0.0 };
            }
        }
        (structure, hess, rng.vector(M * N, -1.0, 1.0))
    }

    fn roles(pinned: &[usize]) -> Vec<RowRole> {
        (0..N + M)
            .map(|i| {
                if pinned.contains(&i) {
                    RowRole::Pinned
                } else {
                    RowRole::Active
                }
            })
            .collect()
    }

    /// `K_W X = R` by a factorization of `K_W` itself.
    fn direct(
        structure: &Structure,
        hess: &[f64],
        jac: &[f64],
        w: &[RowRole],
        rhs: &[f64],
    ) -> Vec<f64> {
        let mut kkt = Kkt::new(N, M, structure).unwrap();
        kkt.assemble(hess, jac, w);
        assert!(kkt.factor_at(0.1, 0.0, &InertiaSettings::default()));
        let mut x = rhs.to_vec();
        kkt.solve(&mut x, 1);
        x
    }

    #[test]
    fn bordered_solves_match_a_factorization_of_the_changed_working_set() {
        let mut rng = TestPoints::new(7);
        let (structure, hess, jac) = problem(&mut rng, 0.5);
        // K₀: variables 1 and 4 pinned, row 2 (index N + 2) outside the set.
        let base = roles(&[1, 4, N + 2]);
        let mut kkt = Kkt::new(N, M, &structure).unwrap();
        kkt.assemble(&hess, &jac, &base);
        assert!(kkt.factor_at(0.1, 0.0, &InertiaSettings::default()));
        let mut border = Bordered::new(&kkt, 0.1).unwrap();
        // Pins of variables and rows, unpins of both, and a set back at K₀.
        let sets: [&[usize]; 5] = [
            &[1, 4, N + 2, 6],
            &[4, N + 2, 6],
            &[4, 6, N, N + 1],
            &[1, 4, N + 2],
            &[0, 3, 5, N + 1],
        ];
        for pinned in sets {
            let w = roles(pinned);
            let rhs = rng.vector(N + M, -2.0, 2.0);
            let expected = direct(&structure, &hess, &jac, &w, &rhs);
            let mut x = rhs.clone();
            assert!(border.solve(&mut kkt, &w, &mut x), "set {pinned:?} refused");
            for (a, b) in x.iter().zip(&expected) {
                assert!(
                    (a - b).abs() <= 1e-10 * (1.0 + b.abs()),
                    "set {pinned:?}: {a} vs {b}"
                );
            }
        }
        // K₀ itself is untouched: still assembled for its own set, and its
        // factorization still solves that set.
        assert_eq!(kkt.roles(), base.as_slice());
        let rhs = rng.vector(N + M, -2.0, 2.0);
        let expected = direct(&structure, &hess, &jac, &base, &rhs);
        let mut x = rhs;
        kkt.solve(&mut x, 1);
        for (a, b) in x.iter().zip(&expected) {
            assert!((a - b).abs() <= 1e-10 * (1.0 + b.abs()), "K₀: {a} vs {b}");
        }
    }

    #[test]
    fn a_set_whose_reduced_hessian_is_indefinite_is_refused() {
        let mut rng = TestPoints::new(11);
        // H = A Aᵀ − 3 I: indefinite; pinning most variables leaves a
        // positive reduced Hessian only for some sets.
        let (structure, hess, jac) = problem(&mut rng, -3.0);
        let settings = InertiaSettings::default();
        let candidates: [&[usize]; 4] = [&[0, 1, 2, 3, 4], &[0, 1, 2, 3], &[0, 1, 2], &[0, 1]];
        let mut base: Option<(Kkt, &[usize])> = None;
        for pinned in candidates {
            let mut kkt = Kkt::new(N, M, &structure).unwrap();
            let w = roles(pinned);
            kkt.assemble(&hess, &jac, &w);
            let good = kkt.factor_at(0.1, 0.0, &settings);
            if good && base.is_none() {
                base = Some((kkt, pinned));
            } else if !good && let Some((mut k0, from)) = base.take() {
                // The first set that needs more regularization: its bordered
                // solve from a good set must be refused.
                let mut border = Bordered::new(&k0, 0.1).unwrap();
                let mut x = vec![1.0; N + M];
                assert!(
                    !border.solve(&mut k0, &w, &mut x),
                    "{pinned:?} from {from:?} accepted"
                );
                assert_eq!(x, vec![1.0; N + M], "a refused solve left rhs changed");
                return;
            }
        }
        panic!("no good set followed by a bad one: the test problem needs another seed");
    }
}
