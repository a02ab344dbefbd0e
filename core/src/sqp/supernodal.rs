//! The triangular solves with a supernodal `LDLᵀ` factor from faer, for one
//! right-hand side.
//!
//! faer's own solve handles any number of right-hand sides through general
//! kernels; the SQP solves one at a time, on small supernodes, where the
//! kernels' set-up costs more than the arithmetic. What lives here: the
//! layout of the factor ([`SupernodalSolve`]) and `x ← (L D Lᵀ)⁻¹ x`. What
//! does not: the factorization itself (faer's numeric `LDLᵀ`, driven by
//! [`super::kkt`]).

use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;

/// Where faer's supernodal `LDLᵀ` keeps each supernode: columns
/// `begin[s]..begin[s + 1]`, a dense column-major block at
/// `l_values[val_ptr[s]..]` of `ncols + below` rows (unit-lower `L` with `D`
/// on its diagonal), the rows below the diagonal block in
/// `rows[row_ptr[s]..row_ptr[s + 1]]`.
pub struct SupernodalSolve {
    begin: Vec<usize>,
    val_ptr: Vec<usize>,
    row_ptr: Vec<usize>,
    rows: Vec<usize>,
}

impl SupernodalSolve {
    /// The layout of a supernodal symbolic factorization.
    pub fn new(sn: &SymbolicSupernodalCholesky<usize>) -> Self {
        let ns = sn.n_supernodes();
        let mut begin = sn.supernode_begin().to_vec();
        begin.push(sn.nrows());
        let mut row_ptr = vec![0];
        let mut rows = Vec::new();
        for s in 0..ns {
            rows.extend_from_slice(sn.supernode(s).pattern());
            row_ptr.push(rows.len());
        }
        SupernodalSolve {
            begin,
            val_ptr: sn.col_ptr_for_val().to_vec(),
            row_ptr,
            rows,
        }
    }

    /// Solves `L D Lᵀ x = b` in place, one right-hand side, with the numeric
    /// factor `l` (faer's `L_values`) and a scratch buffer: the arithmetic of
    /// faer's supernodal solve, without its per-supernode kernel calls and
    /// temporary matrices (the fish strike's `K` at N = 40 has 41 supernodes
    /// of about 18 columns and 16 rows below them; a solve took 22 µs in faer,
    /// 17 µs here).
    pub fn solve(&self, l: &[f64], x: &mut [f64], tmp: &mut Vec<f64>) {
        let ns = self.begin.len() - 1;
        let block = |s: usize| {
            let (start, ncols) = (self.begin[s], self.begin[s + 1] - self.begin[s]);
            let below = &self.rows[self.row_ptr[s]..self.row_ptr[s + 1]];
            let ld = ncols + below.len();
            (
                start,
                ncols,
                below,
                ld,
                &l[self.val_ptr[s]..self.val_ptr[s + 1]],
            )
        };
        // L y = b, column by column; the rows below a supernode's diagonal
        // block are updated through a contiguous buffer.
        for s in 0..ns {
            let (start, ncols, below, ld, v) = block(s);
            tmp.clear();
            tmp.resize(below.len(), 0.0);
            let top = &mut x[start..start + ncols];
            for j in 0..ncols {
                let (col, bot) = v[j * ld..(j + 1) * ld].split_at(ncols);
                let xj = top[j];
                for (xi, lij) in top[j + 1..].iter_mut().zip(&col[j + 1..]) {
                    *xi -= lij * xj;
                }
                for (t, lij) in tmp.iter_mut().zip(bot) {
                    *t += lij * xj;
                }
            }
            for (&r, t) in below.iter().zip(tmp.iter()) {
                x[r] -= t;
            }
        }
        // D z = y.
        for s in 0..ns {
            let (start, ncols, _, ld, v) = block(s);
            for j in 0..ncols {
                x[start + j] *= v[j * ld + j].recip();
            }
        }
        // Lᵀ x = z, backwards, a dot product per column.
        for s in (0..ns).rev() {
            let (start, ncols, below, ld, v) = block(s);
            tmp.clear();
            tmp.extend(below.iter().map(|&r| x[r]));
            let top = &mut x[start..start + ncols];
            for j in (0..ncols).rev() {
                let (col, bot) = v[j * ld..(j + 1) * ld].split_at(ncols);
                top[j] -= dot(bot, tmp) + dot(&col[j + 1..], &top[j + 1..]);
            }
        }
    }
}

/// `Σ a_i b_i` over the shorter of the two, in four interleaved partial sums
/// (a single running sum is one dependent addition per entry, which the
/// compiler may not reorder).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::linalg::cholesky::{
        CholeskySymbolicParams, LdltRef, SymbolicCholeskyRaw, SymmetricOrdering,
        factorize_symbolic_cholesky,
    };
    use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
    use faer::{Conj, MatMut, Par, Side};

    /// An indefinite block-banded matrix (blocks of 5, two blocks of
    /// bandwidth) whose factorization has several supernodes, each with rows
    /// below it; lower triangle as CSC, and the full matrix.
    fn banded(n: usize) -> (Vec<usize>, Vec<usize>, Vec<f64>, Vec<Vec<f64>>) {
        let mut full = vec![vec![0.0; n]; n];
        let (mut ptr, mut idx, mut val) = (vec![0], Vec::new(), Vec::new());
        for c in 0..n {
            for r in c..n {
                if r / 5 <= c / 5 + 1 && (r + 2 * c) % 3 != 1 || r == c {
                    let v = if r == c {
                        // Alternating signs: an indefinite, well-conditioned matrix.
                        if (c / 5) % 2 == 0 {
                            8.0 + c as f64 * 0.1
                        } else {
                            -9.0
                        }
                    } else {
                        ((r * 7 + c * 13) % 11) as f64 / 11.0 - 0.5
                    };
                    idx.push(r);
                    val.push(v);
                    full[r][c] = v;
                    full[c][r] = v;
                }
            }
            ptr.push(idx.len());
        }
        (ptr, idx, val, full)
    }

    #[test]
    fn the_single_right_hand_side_solve_agrees_with_faer_and_solves_the_system() {
        let n = 40;
        let (ptr, idx, val, full) = banded(n);
        // The symbolic analysis reads the upper triangle (as in `kkt`), the
        // numeric factorization the lower one.
        let (mut uptr, mut uidx) = (vec![0], Vec::new());
        for c in 0..n {
            uidx.extend((0..=c).filter(|&r| full[r][c] != 0.0 || r == c));
            uptr.push(uidx.len());
        }
        let sym = factorize_symbolic_cholesky(
            SymbolicSparseColMatRef::new_checked(n, n, &uptr, None, &uidx),
            Side::Upper,
            SymmetricOrdering::Identity,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            },
        )
        .expect("symbolic");
        let SymbolicCholeskyRaw::Supernodal(sn) = sym.raw() else {
            panic!("forced supernodal, got simplicial");
        };
        assert!(
            sn.n_supernodes() > 2,
            "a test of one supernode proves little"
        );
        let mut l = vec![0.0; sym.len_val()];
        let mut mem =
            MemBuffer::new(sym.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()));
        let a = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(n, n, &ptr, None, &idx),
            &val,
        );
        sym.factorize_numeric_ldlt(
            &mut l,
            a,
            Side::Lower,
            LdltRegularization::default(),
            Par::Seq,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .expect("numeric");
        let b: Vec<f64> = (0..n).map(|i| ((i * 5) % 7) as f64 - 3.0).collect();
        let mut ours = b.clone();
        SupernodalSolve::new(sn).solve(&l, &mut ours, &mut Vec::new());
        let mut theirs = b.clone();
        let mut smem = MemBuffer::new(sym.solve_in_place_scratch::<f64>(1, Par::Seq));
        LdltRef::<usize, f64>::new(&sym, &l).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut theirs, n, 1),
            Par::Seq,
            MemStack::new(&mut smem),
        );
        let scale = theirs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..n {
            assert!(
                (ours[i] - theirs[i]).abs() <= 1e-13 * scale,
                "x[{i}]: {} vs {}",
                ours[i],
                theirs[i]
            );
            let ax: f64 = (0..n).map(|j| full[i][j] * ours[j]).sum();
            assert!(
                (ax - b[i]).abs() <= 1e-11 * (1.0 + scale),
                "row {i}: A x = {ax}, b = {}",
                b[i]
            );
        }
    }
}
