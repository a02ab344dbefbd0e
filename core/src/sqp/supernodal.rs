//! The numeric `LDLᵀ` factorization and the triangular solves on faer's
//! supernodal symbolic analysis, for the SQP's small supernodes.
//!
//! faer's numeric factorization and solve handle any matrix through general
//! dense kernels; the fish strike's `K` at N = 40 has 41 supernodes of about
//! 18 columns with 16 rows below them, where the kernels' set-up (dispatch,
//! temporaries, index arrays built per update) costs more than the
//! arithmetic. What lives here: the layout of the factor ([`Supernodal`]),
//! the left-looking numeric factorization into faer's layout (the same
//! unpivoted `LDLᵀ` as faer's, without its dynamic regularization) and
//! `x ← (L D Lᵀ)⁻¹ x` for one right-hand side. What does not: the symbolic
//! analysis (faer's, driven by [`super::kkt`]), regularization and inertia.

use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;

/// A zero pivot met by [`Supernodal::factor`], at this column of the (permuted) matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ZeroPivot(pub usize);

/// One descendant's update of a supernode: the rows `start..` of the
/// descendant's below-diagonal pattern, of which the first `cols` fall in
/// the supernode's columns; `rel[rel_ptr..]` gives every such row's row in
/// the supernode's block.
struct Update {
    from: usize,
    start: usize,
    cols: usize,
    rel_ptr: usize,
}

/// Where faer's supernodal `LDLᵀ` keeps each supernode: columns
/// `begin[s]..begin[s + 1]`, a dense column-major block at
/// `l_values[val_ptr[s]..]` of `ncols + below` rows (unit-lower `L` with `D`
/// on its diagonal), the rows below the diagonal block in
/// `rows[row_ptr[s]..row_ptr[s + 1]]`; and, for the factorization, where
/// every entry of `A` goes and which descendants update each supernode.
pub struct Supernodal {
    begin: Vec<usize>,
    val_ptr: Vec<usize>,
    row_ptr: Vec<usize>,
    rows: Vec<usize>,
    /// `a_slot[e]`: the position in `l_values` of entry `e` of `A`'s lower CSC.
    a_slot: Vec<usize>,
    /// The entries of `A` in the columns of supernode `s`: `a_ptr[s]..a_ptr[s + 1]`.
    a_ptr: Vec<usize>,
    /// The updates of supernode `s`: `updates[update_ptr[s]..update_ptr[s + 1]]`.
    update_ptr: Vec<usize>,
    updates: Vec<Update>,
    rel: Vec<usize>,
}

impl Supernodal {
    /// The layout of a supernodal symbolic factorization of the matrix whose
    /// lower triangle has the CSC pattern `(a_col_ptr, a_row_idx)` (rows
    /// sorted or not, the diagonal present).
    pub fn new(
        sn: &SymbolicSupernodalCholesky<usize>,
        a_col_ptr: &[usize],
        a_row_idx: &[usize],
    ) -> Self {
        let ns = sn.n_supernodes();
        let dim = sn.nrows();
        let mut begin = sn.supernode_begin().to_vec();
        begin.push(dim);
        let mut row_ptr = vec![0];
        let mut rows = Vec::new();
        for s in 0..ns {
            rows.extend_from_slice(sn.supernode(s).pattern());
            row_ptr.push(rows.len());
        }
        let val_ptr = sn.col_ptr_for_val().to_vec();
        let mut super_of = vec![0usize; dim];
        for s in 0..ns {
            super_of[begin[s]..begin[s + 1]].fill(s);
        }
        // Row `r`'s row in the block of supernode `s`, through a map of the
        // rows below `s` (filled for one supernode at a time).
        let mut local = vec![usize::MAX; dim];
        let fill_local = |local: &mut Vec<usize>, s: usize| {
            let nc = begin[s + 1] - begin[s];
            for (i, &r) in rows[row_ptr[s]..row_ptr[s + 1]].iter().enumerate() {
                local[r] = nc + i;
            }
        };
        let local_row = |local: &[usize], s: usize, r: usize| {
            if r < begin[s + 1] {
                r - begin[s]
            } else {
                local[r]
            }
        };
        // The descendants of every supernode: the groups of each
        // supernode's below rows that fall in one later supernode's columns.
        let mut pending: Vec<Vec<(usize, usize, usize)>> = vec![Vec::new(); ns];
        for d in 0..ns {
            let below = &rows[row_ptr[d]..row_ptr[d + 1]];
            // faer's patterns are sorted (its own factorization bisects
            // them): a descendant's rows in one supernode are consecutive.
            debug_assert!(below.windows(2).all(|w| w[0] < w[1]), "sorted rows");
            debug_assert!(
                below.first().is_none_or(|&r| r >= begin[d + 1]),
                "rows below"
            );
            let mut i = 0;
            while i < below.len() {
                let s = super_of[below[i]];
                let mut j = i;
                while j < below.len() && below[j] < begin[s + 1] {
                    j += 1;
                }
                pending[s].push((d, i, j - i));
                i = j;
            }
        }
        let mut a_slot = vec![0usize; a_row_idx.len()];
        let mut update_ptr = vec![0];
        let mut updates = Vec::new();
        let mut rel = Vec::new();
        for s in 0..ns {
            fill_local(&mut local, s);
            let ld = begin[s + 1] - begin[s] + (row_ptr[s + 1] - row_ptr[s]);
            for j in begin[s]..begin[s + 1] {
                for e in a_col_ptr[j]..a_col_ptr[j + 1] {
                    let r = a_row_idx[e];
                    debug_assert!(r >= j, "the lower triangle");
                    a_slot[e] = val_ptr[s] + (j - begin[s]) * ld + local_row(&local, s, r);
                }
            }
            for &(from, start, cols) in &pending[s] {
                let rel_ptr = rel.len();
                for &r in &rows[row_ptr[from] + start..row_ptr[from + 1]] {
                    rel.push(local_row(&local, s, r));
                }
                updates.push(Update {
                    from,
                    start,
                    cols,
                    rel_ptr,
                });
            }
            update_ptr.push(updates.len());
            for &r in &rows[row_ptr[s]..row_ptr[s + 1]] {
                local[r] = usize::MAX;
            }
        }
        let a_ptr = begin.iter().map(|&c| a_col_ptr[c]).collect();
        Supernodal {
            a_ptr,
            begin,
            val_ptr,
            row_ptr,
            rows,
            a_slot,
            update_ptr,
            updates,
            rel,
        }
    }

    /// Factors `A = L D Lᵀ` without pivoting into `l` (faer's `L_values`
    /// layout), from the values of `A`'s lower triangle in the CSC order
    /// given to [`Supernodal::new`], with `a_diag(k)` in place of the
    /// stored diagonal of column `k`. `tmp` is scratch. A pivot that is
    /// exactly zero stops the factorization; tiny or non-finite ones are
    /// left for the caller's inertia count.
    pub fn factor(
        &self,
        a: &[f64],
        a_diag: impl Fn(usize) -> f64,
        l: &mut [f64],
        tmp: &mut Vec<f64>,
    ) -> Result<(), ZeroPivot> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU has the features `factor_fma` is compiled for.
            return unsafe { self.factor_fma(a, a_diag, l, tmp) };
        }
        self.factor_with::<false>(a, a_diag, l, tmp)
    }

    /// [`Supernodal::factor`] compiled for AVX2 with fused multiply-adds:
    /// the sums of [`gemv`] four doubles wide, each multiply-add one instruction.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn factor_fma(
        &self,
        a: &[f64],
        a_diag: impl Fn(usize) -> f64,
        l: &mut [f64],
        tmp: &mut Vec<f64>,
    ) -> Result<(), ZeroPivot> {
        self.factor_with::<true>(a, a_diag, l, tmp)
    }

    /// The factorization, its multiply-adds fused (`FMA`) or not.
    #[inline(always)]
    fn factor_with<const FMA: bool>(
        &self,
        a: &[f64],
        a_diag: impl Fn(usize) -> f64,
        l: &mut [f64],
        tmp: &mut Vec<f64>,
    ) -> Result<(), ZeroPivot> {
        let ns = self.begin.len() - 1;
        for s in 0..ns {
            let nc = self.begin[s + 1] - self.begin[s];
            let ld = nc + (self.row_ptr[s + 1] - self.row_ptr[s]);
            let base = self.val_ptr[s];
            // The block: `A`'s entries and zero fill, then the regularized diagonal.
            l[base..base + nc * ld].fill(0.0);
            let entries = self.a_ptr[s]..self.a_ptr[s + 1];
            for (&slot, &v) in self.a_slot[entries.clone()].iter().zip(&a[entries]) {
                l[slot] = v;
            }
            for j in 0..nc {
                l[base + j * ld + j] = a_diag(self.begin[s] + j);
            }
            // Left-looking: the updates of every descendant first.
            for u in &self.updates[self.update_ptr[s]..self.update_ptr[s + 1]] {
                self.apply_update::<FMA>(u, s, l, tmp);
            }
            // Then the dense panel.
            let panel = &mut l[base..base + nc * ld];
            factor_panel::<FMA>(panel, nc, ld, tmp).map_err(|j| ZeroPivot(self.begin[s] + j))?;
        }
        Ok(())
    }

    /// `A_s ← A_s − L_d D_d L_dᵀ` over the rows and columns of `s` that
    /// descendant `d = u.from` reaches (lower triangle only): for every
    /// column `c` of `s` it reaches, `t = L_d[rows ≥ c, :] (D_d L_d[c, :]ᵀ)`
    /// ([`gemv`]), subtracted at the rows' places in `s`.
    #[inline(always)]
    fn apply_update<const FMA: bool>(
        &self,
        u: &Update,
        s: usize,
        l: &mut [f64],
        tmp: &mut Vec<f64>,
    ) {
        let d = u.from;
        let dnc = self.begin[d + 1] - self.begin[d];
        let dld = dnc + (self.row_ptr[d + 1] - self.row_ptr[d]);
        let len = dld - dnc - u.start;
        let rel = &self.rel[u.rel_ptr..u.rel_ptr + len];
        let sld = self.begin[s + 1] - self.begin[s] + (self.row_ptr[s + 1] - self.row_ptr[s]);
        let (dbase, sbase) = (self.val_ptr[d], self.val_ptr[s]);
        // Rows `dnc + start..` of the descendant's block.
        let top = dnc + u.start;
        tmp.clear();
        tmp.resize(dnc + len, 0.0);
        let (w, t) = tmp.split_at_mut(dnc);
        let (head, rest) = l.split_at_mut(sbase);
        let block = &head[dbase..dbase + dnc * dld];
        for jj in 0..u.cols {
            for (k, wk) in w.iter_mut().enumerate() {
                *wk = block[k * dld + top + jj] * block[k * dld + k];
            }
            let t = &mut t[..len - jj];
            gemv::<FMA>(t, block, dld, top + jj, w);
            debug_assert!(
                rel[jj] < self.begin[s + 1] - self.begin[s],
                "a column of `s`"
            );
            let target = &mut rest[rel[jj] * sld..(rel[jj] + 1) * sld];
            for (t, &r) in t.iter().zip(&rel[jj..]) {
                target[r] -= t;
            }
        }
    }

    /// The length of the factor's values (`l_values`).
    pub fn len_val(&self) -> usize {
        self.val_ptr[self.val_ptr.len() - 1]
    }

    /// Solves `L D Lᵀ x = b` in place, one right-hand side, with the numeric
    /// factor `l` (faer's `L_values`) and a scratch buffer: the arithmetic of
    /// faer's supernodal solve, without its per-supernode kernel calls and
    /// temporary matrices (the fish strike's `K` at N = 40 has 41 supernodes
    /// of about 18 columns and 16 rows below them; a solve took 22 µs in faer,
    /// 17 µs here).
    pub fn solve(&self, l: &[f64], x: &mut [f64], tmp: &mut Vec<f64>) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has the feature `solve_avx2` is compiled for.
            return unsafe { self.solve_avx2(l, x, tmp) };
        }
        self.solve_with(l, x, tmp)
    }

    /// [`Supernodal::solve`] compiled for AVX2: four doubles a register
    /// instead of two, the same operations in the same order (no fused
    /// multiply-adds), hence the same bits as the baseline code (a test
    /// compares the two). On the fish strike's KKT matrix a solve takes 14 %
    /// fewer instructions.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn solve_avx2(&self, l: &[f64], x: &mut [f64], tmp: &mut Vec<f64>) {
        self.solve_with(l, x, tmp)
    }

    /// The arithmetic of [`Supernodal::solve`].
    #[inline(always)]
    fn solve_with(&self, l: &[f64], x: &mut [f64], tmp: &mut Vec<f64>) {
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

/// The dense `LDLᵀ` of one supernode's block (`ld` rows, `nc` columns,
/// column-major, every descendant's update applied): `L` below the
/// diagonal (unit diagonal implied), `D` on it, column by column
/// (left-looking). `tmp` is scratch. `Err(j)`: pivot `j` is zero.
#[inline(always)]
fn factor_panel<const FMA: bool>(
    p: &mut [f64],
    nc: usize,
    ld: usize,
    tmp: &mut Vec<f64>,
) -> Result<(), usize> {
    tmp.clear();
    tmp.resize(nc + ld, 0.0);
    let (w, t) = tmp.split_at_mut(nc);
    for j in 0..nc {
        let (done, rest) = p.split_at_mut(j * ld);
        let col = &mut rest[j..ld];
        if j > 0 {
            // col −= L[j.., :j] (D L[j, :j]ᵀ)
            let w = &mut w[..j];
            for (k, wk) in w.iter_mut().enumerate() {
                *wk = done[k * ld + j] * done[k * ld + k];
            }
            let t = &mut t[..ld - j];
            gemv::<FMA>(t, done, ld, j, w);
            for (x, t) in col.iter_mut().zip(t.iter()) {
                *x -= t;
            }
        }
        let d = col[0];
        if d == 0.0 {
            return Err(j);
        }
        let inv = d.recip();
        for x in &mut col[1..] {
            *x *= inv;
        }
    }
    Ok(())
}

/// `t = A w` for the rows `row0..row0 + t.len()` of the column-major `A`
/// (leading dimension `ld`) and its first `w.len()` columns: eight rows at
/// a time in registers, then four, then one.
#[inline(always)]
fn gemv<const FMA: bool>(t: &mut [f64], a: &[f64], ld: usize, row0: usize, w: &[f64]) {
    let rows = t.len();
    let mut i = 0;
    while i + 8 <= rows {
        strip::<FMA, 8>(&mut t[i..], a, ld, row0 + i, w);
        i += 8;
    }
    if i + 4 <= rows {
        strip::<FMA, 4>(&mut t[i..], a, ld, row0 + i, w);
        i += 4;
    }
    for r in i..rows {
        strip::<FMA, 1>(&mut t[r..], a, ld, row0 + r, w);
    }
}

/// `t[..R] = A[row..row + R, :w.len()] w`, the `R` sums in registers.
#[inline(always)]
fn strip<const FMA: bool, const R: usize>(
    t: &mut [f64],
    a: &[f64],
    ld: usize,
    row: usize,
    w: &[f64],
) {
    let mut acc = [0.0f64; R];
    for (k, &wk) in w.iter().enumerate() {
        let c = &a[k * ld + row..k * ld + row + R];
        for r in 0..R {
            acc[r] = if FMA {
                wk.mul_add(c[r], acc[r])
            } else {
                acc[r] + wk * c[r]
            };
        }
    }
    t[..R].copy_from_slice(&acc);
}

/// `Σ a_i b_i` over the shorter of the two, in four interleaved partial sums
/// (a single running sum is one dependent addition per entry, which the
/// compiler may not reorder).
#[inline(always)]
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

    /// faer's supernodal analysis of the pattern of `full` and its numeric
    /// `LDLᵀ` (lower CSC `ptr`, `idx`, `val`): the reference factor.
    fn faer_factor(
        full: &[Vec<f64>],
        ptr: &[usize],
        idx: &[usize],
        val: &[f64],
    ) -> (
        faer::sparse::linalg::cholesky::SymbolicCholesky<usize>,
        Vec<f64>,
    ) {
        let n = full.len();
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
        let mut l = vec![0.0; sym.len_val()];
        let mut mem =
            MemBuffer::new(sym.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()));
        let a = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(n, n, ptr, None, idx),
            val,
        );
        // A zero pivot leaves faer's factor unfinished; the callers that
        // expect one do not read it.
        let _ = sym.factorize_numeric_ldlt(
            &mut l,
            a,
            Side::Lower,
            LdltRegularization::default(),
            Par::Seq,
            MemStack::new(&mut mem),
            Default::default(),
        );
        (sym, l)
    }

    fn supernodes(
        sym: &faer::sparse::linalg::cholesky::SymbolicCholesky<usize>,
    ) -> &SymbolicSupernodalCholesky<usize> {
        let SymbolicCholeskyRaw::Supernodal(sn) = sym.raw() else {
            panic!("forced supernodal, got simplicial");
        };
        sn
    }

    /// The diagonal of the lower CSC `(ptr, idx, val)`, column by column.
    fn diagonal_of(ptr: &[usize], idx: &[usize], val: &[f64]) -> Vec<f64> {
        (0..ptr.len() - 1)
            .map(|c| {
                (ptr[c]..ptr[c + 1])
                    .find(|&e| idx[e] == c)
                    .map_or(0.0, |e| val[e])
            })
            .collect()
    }

    /// The banded test matrix of order `n` and faer's factor of it.
    struct Reference {
        ptr: Vec<usize>,
        idx: Vec<usize>,
        val: Vec<f64>,
        full: Vec<Vec<f64>>,
        sym: faer::sparse::linalg::cholesky::SymbolicCholesky<usize>,
        l: Vec<f64>,
    }

    fn banded_reference(n: usize) -> Reference {
        let (ptr, idx, val, full) = banded(n);
        let (sym, l) = faer_factor(&full, &ptr, &idx, &val);
        assert!(
            supernodes(&sym).n_supernodes() > 2,
            "a test of one supernode proves little"
        );
        Reference {
            ptr,
            idx,
            val,
            full,
            sym,
            l,
        }
    }

    #[test]
    fn the_numeric_factorization_agrees_with_faers_entry_by_entry_plain_and_fused() {
        let Reference {
            ptr,
            idx,
            val,
            sym,
            l: theirs,
            ..
        } = banded_reference(40);
        let layout = Supernodal::new(supernodes(&sym), &ptr, &idx);
        assert!(
            !layout.updates.is_empty(),
            "no supernode updates another: the left-looking updates go untested"
        );
        let diag = diagonal_of(&ptr, &idx, &val);
        let mut ours = vec![f64::NAN; theirs.len()];
        layout
            .factor(&val, |k| diag[k], &mut ours, &mut Vec::new())
            .expect("no zero pivot");
        let mut plain = vec![f64::NAN; theirs.len()];
        layout
            .factor_with::<false>(&val, |k| diag[k], &mut plain, &mut Vec::new())
            .expect("no zero pivot");
        let scale = theirs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (i, ((a, b), c)) in ours.iter().zip(&theirs).zip(&plain).enumerate() {
            assert!(
                (a - b).abs() <= 1e-13 * scale,
                "L_values[{i}]: {a} vs faer's {b}"
            );
            assert!(
                (c - b).abs() <= 1e-13 * scale,
                "L_values[{i}] plain: {c} vs faer's {b}"
            );
        }
    }

    #[test]
    fn the_diagonal_given_replaces_the_stored_one() {
        // A shifted diagonal factors as the matrix with that diagonal stored.
        let n = 30;
        let (ptr, idx, mut val, mut full) = banded(n);
        let diag = diagonal_of(&ptr, &idx, &val);
        let shift = |k: usize| diag[k] + if diag[k] > 0.0 { 0.5 } else { -0.25 };
        let (sym, _) = faer_factor(&full, &ptr, &idx, &val);
        let layout = Supernodal::new(supernodes(&sym), &ptr, &idx);
        let mut ours = vec![0.0; sym.len_val()];
        layout
            .factor(&val, shift, &mut ours, &mut Vec::new())
            .expect("no zero pivot");
        for c in 0..n {
            let e = (ptr[c]..ptr[c + 1])
                .find(|&e| idx[e] == c)
                .expect("diagonal");
            val[e] = shift(c);
            full[c][c] = shift(c);
        }
        let (_, theirs) = faer_factor(&full, &ptr, &idx, &val);
        let scale = theirs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in ours.iter().zip(&theirs) {
            assert!((a - b).abs() <= 1e-13 * scale, "{a} vs {b}");
        }
    }

    #[test]
    fn an_exactly_zero_pivot_is_reported_at_its_column() {
        // [[1, 1, 0], [1, 1, 1], [0, 1, 2]]: D = (1, 0, …) — pivot 1 is zero.
        let full = vec![
            vec![1.0, 1.0, 0.0],
            vec![1.0, 1.0, 1.0],
            vec![0.0, 1.0, 2.0],
        ];
        let (ptr, idx, val) = (
            vec![0, 2, 4, 5],
            vec![0, 1, 1, 2, 2],
            vec![1.0, 1.0, 1.0, 1.0, 2.0],
        );
        let (sym, _) = faer_factor(&full, &ptr, &idx, &val);
        let layout = Supernodal::new(supernodes(&sym), &ptr, &idx);
        let diag = diagonal_of(&ptr, &idx, &val);
        let mut l = vec![0.0; sym.len_val()];
        assert_eq!(
            layout.factor(&val, |k| diag[k], &mut l, &mut Vec::new()),
            Err(ZeroPivot(1))
        );
    }

    #[test]
    fn the_solve_for_wider_registers_gives_the_baseline_bits() {
        // `solve` dispatches to the AVX2 build where the CPU has it; the
        // test's own inlined copy of `solve_with` is the baseline (SSE2) build.
        let n = 60;
        let Reference {
            ptr, idx, sym, l, ..
        } = banded_reference(n);
        let layout = Supernodal::new(supernodes(&sym), &ptr, &idx);
        for seed in 0..5usize {
            let b: Vec<f64> = (0..n)
                .map(|i| (((i + 3 * seed) * 37) % 23) as f64 / 7.0 - 1.5)
                .collect();
            let (mut dispatched, mut baseline) = (b.clone(), b);
            layout.solve(&l, &mut dispatched, &mut Vec::new());
            layout.solve_with(&l, &mut baseline, &mut Vec::new());
            for (i, (a, c)) in dispatched.iter().zip(&baseline).enumerate() {
                assert_eq!(a.to_bits(), c.to_bits(), "x[{i}]: {a:e} vs {c:e}");
            }
        }
    }

    #[test]
    fn the_single_right_hand_side_solve_agrees_with_faer_and_solves_the_system() {
        let n = 40;
        let Reference {
            ptr,
            idx,
            full,
            sym,
            l,
            ..
        } = banded_reference(n);
        let sn = supernodes(&sym);
        let b: Vec<f64> = (0..n).map(|i| ((i * 5) % 7) as f64 - 3.0).collect();
        let mut ours = b.clone();
        Supernodal::new(sn, &ptr, &idx).solve(&l, &mut ours, &mut Vec::new());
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
