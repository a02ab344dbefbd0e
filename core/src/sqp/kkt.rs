//! The KKT system of an equality-constrained QP step, with inertia control.
//!
//! ```text
//! K = [ H + δ_w I    J_Wᵀ  ] [ d ]   [ −g   ]
//!     [ J_W        −δ_c I  ] [ λ ] = [ −r_W ]
//! ```
//!
//! The pattern of `K` (upper triangle, CSC) is built once from the NLP's
//! block structure, with a slot map from every Hessian and Jacobian value to
//! its position, so each iteration only refills values. The symbolic
//! analysis (a saddle-point-safe AMD ordering, elimination tree) of faer's supernodal `LDLᵀ` is
//! done once per pattern ([`KktSymbolic`], shared through an `Arc` by the
//! [`Kkt`]s of every solve of that structure — the starts of a multistart);
//! each iteration does one numeric factorization per trial regularization.
//! The values are assembled straight into faer's order (the lower triangle of
//! `P K Pᵀ`: the slot maps point there), so no factorization permutes or
//! scatters them again (faer's per-factorization permutation took about a
//! fifth of each factorization of the fish strike's `K`); the numeric
//! factorization and the triangular solves on faer's supernodal analysis
//! are this crate's own ([`super::supernodal`]: faer's general kernels cost
//! more than the arithmetic on supernodes of about 18 columns).
//!
//! The working set enters through the values only, so the pattern never
//! changes: a variable held at a bound (or fixed) gets an identity row and
//! column (`d_j` prescribed), an inequality row outside the working set an
//! identity-like `−1` diagonal (its multiplier is zero).
//!
//! Inertia control (as IPOPT, Wächter & Biegler 2006, Alg. IC): the step is
//! a descent step on the constraints' null space exactly when `K` has `n`
//! positive and `m` negative eigenvalues. `LDLᵀ` without pivoting reveals the
//! inertia in the signs of `D` (Sylvester's law); when they are wrong, `δ_w`
//! grows geometrically and `K` is refactored; a (near-)zero pivot means
//! rank-deficient constraints and switches on `δ_c`. What does not live here:
//! the choice of working set and the QP fallback (see [`super::step`]).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::SymbolicSparseColMatRef;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::amd;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering, factorize_symbolic_cholesky,
};
use std::sync::Arc;

use faer::Side;

use super::supernodal::Supernodal;
use crate::nlp::Structure;

const NONE: usize = usize::MAX;

/// A constraint row's pivot counts as zero below this fraction of its
/// natural Schur-complement size (see [`Kkt::factor`]'s inertia count).
const ROW_ZERO: f64 = 1e-12;

/// The floor `τ = DIAGONAL_FLOOR · max|K|` of a diagonal entry in a row's
/// natural Schur-complement size.
const DIAGONAL_FLOOR: f64 = 1e-8;

/// The fixed upper-triangular CSC pattern of `K` and the slot maps into it.
#[derive(Debug)]
pub struct KktPattern {
    /// Number of variables `n`.
    pub n: usize,
    /// Number of constraints `m`.
    pub m: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// For every Hessian value (block-major, full blocks): its slot, or NONE for the lower half.
    hess_slot: Vec<usize>,
    /// For every Jacobian value: its slot.
    jac_slot: Vec<usize>,
    /// The diagonal slot of every row of `K`.
    diag_slot: Vec<usize>,
    /// Off-diagonal slots in row/column `i` of `K` (`touching[touch_ptr[i]..touch_ptr[i + 1]]`),
    /// for pinning variables and dropping rows.
    touching: Vec<usize>,
    /// The other row/column of every slot in `touching`.
    touch_other: Vec<usize>,
    touch_ptr: Vec<usize>,
}

impl KktPattern {
    /// Builds the pattern of `K` for an NLP with `n` variables, `m` constraints and `structure`.
    ///
    /// Every Hessian and Jacobian value, and every diagonal entry, is a
    /// *request* for the slot of its `(row, col)` entry of the upper
    /// triangle, numbered as the values are stored: the Hessian blocks' full
    /// row-major values (value `(a, b)`, `a ≤ b`, asks for entry
    /// `(min(g_a, g_b), max(g_a, g_b))`; the lower half's numbers go
    /// unasked), then the Jacobian values (constraint `i` is row `n + i`),
    /// then one diagonal request per row. Column by column, from the blocks
    /// that reach it (the Hessian blocks holding variable `c`, the Jacobian
    /// blocks of constraint `c − n`), a column's distinct rows, sorted, are
    /// its slots, and each request is handed the slot of its row. Linear in
    /// the number of structure values, the lookups confined to one column
    /// and its blocks (two counting sorts of all requests, the earlier
    /// method, made the fish strike's symbolic analysis at N = 40 take
    /// 1.23 ms instead of 1.07 ms).
    pub fn new(n: usize, m: usize, structure: &Structure) -> Self {
        let dim = n + m;
        let (n_hess, n_jac) = (structure.hessian_len(), structure.jacobian_len());
        // Requests 0..n_hess are Hessian values, n_hess.. Jacobian values,
        // then one diagonal request per row of `K`; `hess_base` and
        // `jac_base` hold the first request of every block.
        let diag_request = n_hess + n_jac;
        let mut hess_base = Vec::with_capacity(structure.hessian.len());
        let mut next = 0;
        for block in &structure.hessian {
            hess_base.push(next);
            next += block.len() * block.len();
        }
        let mut jac_base = Vec::with_capacity(structure.jacobian.len());
        for b in &structure.jacobian {
            jac_base.push(next);
            next += b.rows * b.cols.len();
        }
        // (block, position) of every variable's places in the Hessian blocks,
        // and (block, row) of every constraint's rows of Jacobian blocks.
        let occurrences =
            Incidence::new(
                n,
                structure.hessian.iter().enumerate().flat_map(|(t, block)| {
                    block.iter().enumerate().map(move |(p, &g)| (g, (t, p)))
                }),
            );
        let rows_of = Incidence::new(
            m,
            structure
                .jacobian
                .iter()
                .enumerate()
                .flat_map(|(t, b)| (0..b.rows).map(move |r| (b.row0 + r, (t, r)))),
        );
        let mut col_ptr = Vec::with_capacity(dim + 1);
        let mut row_idx = Vec::with_capacity(diag_request / 2 + dim);
        let mut slot_of = vec![NONE; diag_request + dim];
        // `listed[r] == c`: row `r` is already in column `c`; `pos[r]`: its slot there.
        let mut listed = vec![NONE; dim];
        let mut pos = vec![0usize; dim];
        col_ptr.push(0);
        for c in 0..dim {
            let start = row_idx.len();
            // The rows other than the diagonal (all above it in the upper
            // triangle), listed once, with their range; then put in order by
            // a scan of the range when it is short (a block-banded column),
            // else sorted.
            let (mut lo, mut hi) = (usize::MAX, 0);
            let mut list = |r: usize| {
                if r != c && listed[r] != c {
                    listed[r] = c;
                    row_idx.push(r);
                    lo = lo.min(r);
                    hi = hi.max(r);
                }
            };
            if c < n {
                for &(t, _) in occurrences.of(c) {
                    structure.hessian[t]
                        .iter()
                        .filter(|&&g| g <= c)
                        .for_each(|&g| list(g));
                }
            } else {
                for &(t, _) in rows_of.of(c - n) {
                    structure.jacobian[t].cols.iter().for_each(|&g| list(g));
                }
            }
            let count = row_idx.len() - start;
            if count > 0 && hi - lo < 4 * count {
                row_idx.truncate(start);
                row_idx.extend((lo..=hi).filter(|&r| listed[r] == c));
            } else {
                row_idx[start..].sort_unstable();
            }
            listed[c] = c;
            row_idx.push(c);
            for (s, &r) in row_idx.iter().enumerate().skip(start) {
                pos[r] = s;
            }
            if c < n {
                // Value (a, b), a ≤ b, of a block asks for its entry's slot
                // in column max(g_a, g_b); here that column is g_q = c.
                for &(t, q) in occurrences.of(c) {
                    let block = &structure.hessian[t];
                    let k = block.len();
                    for (b, &g) in block.iter().enumerate() {
                        if g <= c {
                            slot_of[hess_base[t] + b.min(q) * k + b.max(q)] = pos[g];
                        }
                    }
                }
            } else {
                for &(t, r) in rows_of.of(c - n) {
                    let cols = &structure.jacobian[t].cols;
                    let first = jac_base[t] + r * cols.len();
                    for (j, &g) in cols.iter().enumerate() {
                        slot_of[first + j] = pos[g];
                    }
                }
            }
            slot_of[diag_request + c] = pos[c];
            col_ptr.push(row_idx.len());
        }
        let diag_slot = slot_of.split_off(diag_request);
        let jac_slot = slot_of.split_off(n_hess);
        let hess_slot = slot_of;
        // Off-diagonal slots touching every row/column, as flat lists.
        let mut touch_ptr = vec![0usize; dim + 1];
        for c in 0..dim {
            for &r in &row_idx[col_ptr[c]..col_ptr[c + 1]] {
                if r != c {
                    touch_ptr[r + 1] += 1;
                    touch_ptr[c + 1] += 1;
                }
            }
        }
        for i in 0..dim {
            touch_ptr[i + 1] += touch_ptr[i];
        }
        let mut touching = vec![0usize; touch_ptr[dim]];
        let mut touch_other = vec![0usize; touch_ptr[dim]];
        let mut next = touch_ptr.clone();
        for c in 0..dim {
            for s in col_ptr[c]..col_ptr[c + 1] {
                let r = row_idx[s];
                if r != c {
                    touching[next[r]] = s;
                    touch_other[next[r]] = c;
                    next[r] += 1;
                    touching[next[c]] = s;
                    touch_other[next[c]] = r;
                    next[c] += 1;
                }
            }
        }
        KktPattern {
            n,
            m,
            col_ptr,
            row_idx,
            hess_slot,
            jac_slot,
            diag_slot,
            touch_ptr,
            touching,
            touch_other,
        }
    }

    /// Points every slot map (Hessian, Jacobian, diagonal, touching) at
    /// `slot[s]` instead of slot `s`: the values are then stored in another
    /// order (the permuted lower triangle that is factored); `col_ptr` and
    /// `row_idx` still describe `K`, entry `e` stored at `slot[e]`.
    fn relabel(&mut self, slot: &[usize]) {
        for s in &mut self.hess_slot {
            if *s != NONE {
                *s = slot[*s];
            }
        }
        for s in self
            .jac_slot
            .iter_mut()
            .chain(&mut self.diag_slot)
            .chain(&mut self.touching)
        {
            *s = slot[*s];
        }
    }

    /// The off-diagonal slots in row/column `i` of `K`.
    fn touching(&self, i: usize) -> &[usize] {
        &self.touching[self.touch_ptr[i]..self.touch_ptr[i + 1]]
    }

    /// Dimension `n + m` of `K`.
    pub fn dim(&self) -> usize {
        self.n + self.m
    }

    /// Number of stored entries of the upper triangle.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }
}

/// For every item `0..len`, the places it occurs (a flat adjacency list
/// built by one counting pass): [`Incidence::of`].
struct Incidence {
    ptr: Vec<usize>,
    places: Vec<(usize, usize)>,
}

impl Incidence {
    /// From `(item, place)` pairs, the places of every item in the order given.
    fn new(len: usize, pairs: impl Iterator<Item = (usize, (usize, usize))> + Clone) -> Self {
        let mut ptr = vec![0usize; len + 1];
        for (i, _) in pairs.clone() {
            ptr[i + 1] += 1;
        }
        for i in 0..len {
            ptr[i + 1] += ptr[i];
        }
        let mut places = vec![(0, 0); ptr[len]];
        let mut next = ptr.clone();
        for (i, place) in pairs {
            places[next[i]] = place;
            next[i] += 1;
        }
        Incidence { ptr, places }
    }

    /// The places of item `i`.
    fn of(&self, i: usize) -> &[(usize, usize)] {
        &self.places[self.ptr[i]..self.ptr[i + 1]]
    }
}

/// How one row of `K` takes part in the step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowRole {
    /// A free variable, or a constraint in the working set.
    Active,
    /// A variable held at a bound (prescribed step), or a constraint outside the working set.
    Pinned,
}

/// The counted inertia of a factorization.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Inertia {
    /// Positive pivots.
    pub positive: usize,
    /// Negative pivots.
    pub negative: usize,
    /// Pivots too small to trust.
    pub tiny: usize,
}

/// Regularization parameters of the inertia-control loop (IPOPT's defaults).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InertiaSettings {
    /// First trial `δ_w` when none was needed before. Default `1e-4`.
    pub first_delta_w: f64,
    /// Smallest `δ_w`. Default `1e-20`.
    pub min_delta_w: f64,
    /// Largest `δ_w` before giving up. Default `1e40`.
    pub max_delta_w: f64,
    /// Growth factor of `δ_w` when the last step needed none, or once the
    /// trial is 1e5 times its `δ_w` (IPOPT's rule). Default 100.
    pub first_growth: f64,
    /// Growth factor of `δ_w` otherwise. Default 8.
    pub growth: f64,
    /// Reduction of the last step's `δ_w` for the first trial. Default 1/3.
    pub decrease: f64,
    /// `δ_c` used when the constraints look rank deficient. Default `1e-8`.
    pub delta_c: f64,
    /// A variable's pivot below `tiny_pivot · max|K|` counts as zero (a
    /// constraint row's is measured against its own Schur-complement size
    /// instead; see `ROW_ZERO`). Default `1e-16`, round-off level: at `1e-14`
    /// the legitimately small Schur complements of badly scaled DEL rows (the
    /// yaw rows of an `eua` strike) counted as zero, `δ_c` went on, the
    /// working-set rows no longer held and the solver crept on convexified
    /// QP steps (11 `eua` starts of one instance: 5 optimal in 21 s before,
    /// 11 optimal in 1.3 s after).
    pub tiny_pivot: f64,
}

impl Default for InertiaSettings {
    fn default() -> Self {
        InertiaSettings {
            first_delta_w: 1e-4,
            min_delta_w: 1e-20,
            max_delta_w: 1e40,
            first_growth: 100.0,
            growth: 8.0,
            decrease: 1.0 / 3.0,
            delta_c: 1e-8,
            tiny_pivot: 1e-16,
        }
    }
}

/// The outcome of [`Kkt::factor_with_inertia_control`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Regularization {
    /// The `δ_w` used.
    pub delta_w: f64,
    /// The `δ_c` used.
    pub delta_c: f64,
    /// Number of numeric factorizations it took.
    pub factorizations: usize,
}

/// Failure of the inertia-control loop.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KktError {
    /// No `δ_w ≤ max_delta_w` gave the right inertia.
    #[error(
        "the KKT matrix has the wrong inertia even with δ_w = {delta_w:e} ({positive} positive, {negative} negative pivots for n = {n}, m = {m})"
    )]
    Inertia {
        /// The last `δ_w` tried.
        delta_w: f64,
        /// Positive pivots seen.
        positive: usize,
        /// Negative pivots seen.
        negative: usize,
        /// Variables.
        n: usize,
        /// Constraints.
        m: usize,
    },
    /// The symbolic analysis failed.
    #[error("symbolic analysis of the KKT matrix failed: {0}")]
    Symbolic(String),
}

/// The part of [`Kkt`] that depends on the NLP's structure alone: the
/// pattern of `K`, the elimination order and faer's symbolic `LDLᵀ` — the
/// symbolic half of faer's symbolic/numeric split. Built once per structure
/// ([`KktSymbolic::new`]) and shared, through an `Arc`, by every [`Kkt`] of
/// that structure ([`Kkt::from_symbolic`]): the starts of a multistart
/// factor their own values on one analysis.
pub struct KktSymbolic {
    pattern: KktPattern,
    /// The elimination order: pivot `k` is row `fwd[k]` of `K`.
    fwd: Vec<usize>,
    /// `P K Pᵀ` (lower CSC): the matrix factored.
    permuted: PermutedPattern,
    /// Where the factor keeps the pivot `D_kk` of every column in `l_values`.
    d_slots: Vec<usize>,
    /// faer's supernodal analysis as this crate's numeric factorization and
    /// single-right-hand-side solve use it.
    supernodes: Supernodal,
}

/// A KKT matrix with its values, its symbolic analysis and its last factorization.
pub struct Kkt {
    /// What depends on the structure alone (shared by solvers of one structure).
    sym: Arc<KktSymbolic>,
    /// Values of `K` without regularization, stored in faer's order (the
    /// lower triangle of `P K Pᵀ`; the pattern's slot maps point there).
    base: Vec<f64>,
    /// The values pinning overwrote in the last assembly (the off-diagonal
    /// slots and diagonals of pinned rows and columns; stale elsewhere).
    unpinned: Vec<f64>,
    /// `max(max|base|, 1)`, the scale of `K` without regularization.
    scale: f64,
    /// `Σ_j J_ij²` of every constraint row `i` as assembled (a bound for the inertia count).
    row_square: Vec<f64>,
    /// Scratch: `1 / (|K_jj| + τ)` of every variable, and a permuted right-hand side.
    inv_diag: Vec<f64>,
    rhs: Vec<f64>,
    /// Scratch of the supernodal factorization and solve.
    supernodal_tmp: Vec<f64>,
    l_values: Vec<f64>,
    roles: Vec<RowRole>,
    factored: bool,
    /// The `δ_w` of the last step ([`Kkt::remember_delta_w`]; 0: none, or
    /// none since [`Kkt::reset`]): where the inertia control's trials start.
    last_delta_w: f64,
    /// The `δ_w` of the last factorization.
    delta_w: f64,
    /// Smallest `δ_w` to try (0: try none first); see [`Kkt::set_delta_floor`].
    delta_floor: f64,
    delta_c: f64,
}

impl std::fmt::Debug for Kkt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Kkt")
            .field("dim", &self.sym.pattern.dim())
            .field("nnz", &self.sym.pattern.nnz())
            .finish()
    }
}

/// The elimination order of `K`: AMD, with every constraint row delayed
/// until its variables are eliminated.
///
/// `LDLᵀ` without pivoting breaks down on a saddle point whose zero
/// `(2,2)` diagonal is eliminated before any variable it couples to: the
/// pivot is `−δ_c` (or 0), and elimination through it loses about
/// `log₁₀(1/δ_c)` digits — enough to spoil the multipliers near a solution.
/// AMD alone does exactly that to low-degree rows (a terminal condition on
/// three coordinates, for instance). After its variables are eliminated a
/// row's pivot is its Schur complement `−J H⁻¹ Jᵀ`, nonzero when the
/// constraints are independent. Variables of high degree (a free time step
/// couples to every row) do not hold rows back: they are AMD's dense nodes,
/// eliminated last anyway.
fn saddle_point_ordering(p: &KktPattern) -> Result<(Vec<usize>, Vec<usize>), KktError> {
    let dim = p.dim();
    let mut amd = vec![0usize; dim];
    let mut amd_inv = vec![0usize; dim];
    let sym = SymbolicSparseColMatRef::new_checked(dim, dim, &p.col_ptr, None, &p.row_idx);
    let mut mem = MemBuffer::new(amd::order_scratch::<usize>(dim, p.nnz()));
    amd::order(
        &mut amd,
        &mut amd_inv,
        sym,
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| KktError::Symbolic(format!("{e:?}")))?;
    // Degree of every variable in the graph of `K` (its off-diagonal
    // entries, the slots touching it), and AMD's own threshold of a dense
    // node (`10 √dim`, at least 16).
    let degree: Vec<usize> = p.touch_ptr.windows(2).map(|w| w[1] - w[0]).collect();
    let dense = ((10.0 * (dim as f64).sqrt()) as usize).max(16);
    // For every row, how many of its (non-dense) variables are still to come;
    // for every variable, the rows waiting on it.
    // (`rows_of` flat: the rows of variable `r` are `rows_of[rows_ptr[r]..rows_ptr[r + 1]]`.)
    let mut waiting = vec![0usize; dim];
    let mut rows_ptr = vec![0usize; p.n + 1];
    for c in p.n..dim {
        for &r in &p.row_idx[p.col_ptr[c]..p.col_ptr[c + 1]] {
            if r < p.n && degree[r] <= dense {
                waiting[c] += 1;
                rows_ptr[r + 1] += 1;
            }
        }
    }
    for r in 0..p.n {
        rows_ptr[r + 1] += rows_ptr[r];
    }
    let mut rows_of = vec![0usize; rows_ptr[p.n]];
    let mut next = rows_ptr.clone();
    for c in p.n..dim {
        for &r in &p.row_idx[p.col_ptr[c]..p.col_ptr[c + 1]] {
            if r < p.n && degree[r] <= dense {
                rows_of[next[r]] = c;
                next[r] += 1;
            }
        }
    }
    let mut fwd = Vec::with_capacity(dim);
    let mut placed = vec![false; dim];
    for &node in &amd {
        if node >= p.n {
            if waiting[node] == 0 && !placed[node] {
                placed[node] = true;
                fwd.push(node);
            }
            continue;
        }
        fwd.push(node);
        placed[node] = true;
        for &row in &rows_of[rows_ptr[node]..rows_ptr[node + 1]] {
            waiting[row] -= 1;
            if waiting[row] == 0 && !placed[row] && amd_inv[row] < amd_inv[node] {
                placed[row] = true;
                fwd.push(row);
            }
        }
    }
    debug_assert_eq!(fwd.len(), dim);
    let mut inv = vec![0usize; dim];
    for (k, &i) in fwd.iter().enumerate() {
        inv[i] = k;
    }
    Ok((fwd, inv))
}

/// The lower triangle of `P K Pᵀ` in CSC form, with the slot of every entry of `K`'s pattern.
struct PermutedPattern {
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// `slot[s]`: where slot `s` of [`KktPattern`] goes.
    slot: Vec<usize>,
}

impl PermutedPattern {
    /// The lower triangle of `P K Pᵀ`, with `inv[i]` the new index of row `i`.
    fn new(p: &KktPattern, inv: &[usize]) -> Self {
        let dim = p.dim();
        let nnz = p.nnz();
        // Where every slot of `K` lands, as (row, col) of the permuted lower
        // triangle, and how many land in every row and column.
        let mut at = Vec::with_capacity(nnz);
        let mut by_row = vec![0usize; dim + 1];
        let mut by_col = vec![0usize; dim + 1];
        for c in 0..dim {
            let pc = inv[c];
            for &r in &p.row_idx[p.col_ptr[c]..p.col_ptr[c + 1]] {
                let pr = inv[r];
                let (row, col) = (pr.max(pc), pr.min(pc));
                by_row[row + 1] += 1;
                by_col[col + 1] += 1;
                at.push((row, col));
            }
        }
        for i in 0..dim {
            by_row[i + 1] += by_row[i];
            by_col[i + 1] += by_col[i];
        }
        // Counting sort by row, then a stable counting sort by column:
        // every column's rows come out sorted.
        let mut row_sorted = vec![0usize; nnz];
        let mut next = by_row;
        for (s, &(row, _)) in at.iter().enumerate() {
            row_sorted[next[row]] = s;
            next[row] += 1;
        }
        let mut row_idx = vec![0usize; nnz];
        let mut slot = vec![0usize; nnz];
        let mut next = by_col.clone();
        for &s in &row_sorted {
            let (row, col) = at[s];
            row_idx[next[col]] = row;
            slot[s] = next[col];
            next[col] += 1;
        }
        PermutedPattern {
            col_ptr: by_col,
            row_idx,
            slot,
        }
    }

    /// The upper triangle (the transpose), as `(col_ptr, row_idx)`, rows sorted.
    fn upper(&self) -> (Vec<usize>, Vec<usize>) {
        let dim = self.col_ptr.len() - 1;
        let mut col_ptr = vec![0usize; dim + 1];
        for &r in &self.row_idx {
            col_ptr[r + 1] += 1;
        }
        for i in 0..dim {
            col_ptr[i + 1] += col_ptr[i];
        }
        let mut row_idx = vec![0usize; self.row_idx.len()];
        let mut next = col_ptr.clone();
        for c in 0..dim {
            for &r in &self.row_idx[self.col_ptr[c]..self.col_ptr[c + 1]] {
                row_idx[next[r]] = c;
                next[r] += 1;
            }
        }
        (col_ptr, row_idx)
    }
}

impl std::fmt::Debug for KktSymbolic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KktSymbolic")
            .field("dim", &self.pattern.dim())
            .field("nnz", &self.pattern.nnz())
            .finish()
    }
}

impl KktSymbolic {
    /// Builds the pattern of `K` and its symbolic analysis for an NLP with
    /// `n` variables, `m` constraints and `structure`.
    pub fn new(n: usize, m: usize, structure: &Structure) -> Result<Arc<Self>, KktError> {
        let mut pattern = KktPattern::new(n, m, structure);
        let dim = pattern.dim();
        let (fwd, inv) = saddle_point_ordering(&pattern)?;
        // The symbolic analysis reads the upper triangle of `P K Pᵀ`; the
        // supernodal numeric factorization the lower one, without copying it.
        let permuted = PermutedPattern::new(&pattern, &inv);
        // Values are assembled straight into faer's order.
        pattern.relabel(&permuted.slot);
        let (upper_ptr, upper_idx) = permuted.upper();
        // Supernodal: on the fish strike's KKT matrix (dim 714 at N = 40) it
        // factors in ~15 % less time than the simplicial code faer's AUTO
        // picks (measured with the solver's step time at N = 40 and 160).
        let threshold = SupernodalThreshold::FORCE_SUPERNODAL;
        let symbolic = factorize_symbolic_cholesky(
            SymbolicSparseColMatRef::new_checked(dim, dim, &upper_ptr, None, &upper_idx),
            Side::Upper,
            SymmetricOrdering::Identity,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: threshold,
                ..Default::default()
            },
        )
        .map_err(|e| KktError::Symbolic(format!("{e:?}")))?;
        // `FORCE_SUPERNODAL` always gives a supernodal analysis (faer picks
        // simplicial only below the threshold of its flop ratio, here 0).
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else {
            return Err(KktError::Symbolic(
                "faer returned a simplicial analysis where a supernodal one was forced".into(),
            ));
        };
        let mut d_slots = Vec::with_capacity(dim);
        for s in 0..sn.n_supernodes() {
            let (b, e) = (sn.supernode_begin()[s], sn.supernode_end()[s]);
            let ncols = e - b;
            let rows = ncols + (sn.col_ptr_for_row_idx()[s + 1] - sn.col_ptr_for_row_idx()[s]);
            let base = sn.col_ptr_for_val()[s];
            for j in 0..ncols {
                d_slots.push(base + j * rows + j);
            }
        }
        let supernodes = Supernodal::new(sn, &permuted.col_ptr, &permuted.row_idx);
        Ok(Arc::new(KktSymbolic {
            pattern,
            fwd,
            permuted,
            d_slots,
            supernodes,
        }))
    }

    /// The pattern of `K`.
    pub fn pattern(&self) -> &KktPattern {
        &self.pattern
    }
}

impl Kkt {
    /// Builds the pattern and its symbolic analysis (done once per problem structure).
    pub fn new(n: usize, m: usize, structure: &Structure) -> Result<Self, KktError> {
        Ok(Kkt::from_symbolic(KktSymbolic::new(n, m, structure)?))
    }

    /// A KKT system on an existing symbolic analysis, with buffers of its own.
    pub fn from_symbolic(sym: Arc<KktSymbolic>) -> Self {
        let (n, dim, nnz) = (sym.pattern.n, sym.pattern.dim(), sym.pattern.nnz());
        let len_val = sym.supernodes.len_val();
        Kkt {
            inv_diag: vec![0.0; n],
            rhs: vec![0.0; dim],
            supernodal_tmp: Vec::with_capacity(dim),
            base: vec![0.0; nnz],
            unpinned: vec![0.0; nnz],
            scale: 1.0,
            row_square: vec![0.0; dim - n],
            l_values: vec![0.0; len_val],
            roles: vec![RowRole::Active; dim],
            factored: false,
            last_delta_w: 0.0,
            delta_c: 0.0,
            delta_w: 0.0,
            delta_floor: 0.0,
            sym,
        }
    }

    /// The shared symbolic part.
    pub fn symbolic(&self) -> &Arc<KktSymbolic> {
        &self.sym
    }

    /// Sets the smallest `δ_w` the next factorizations try (0: try `δ_w = 0` first).
    pub fn set_delta_floor(&mut self, floor: f64) {
        self.delta_floor = floor;
    }

    /// The smallest `δ_w` the next factorizations try.
    pub fn delta_floor(&self) -> f64 {
        self.delta_floor
    }

    /// Remembers the `δ_w` of the step just computed: the next step's
    /// inertia control starts from it (a third of it first, growing ×8).
    ///
    /// The memory is the step's, not the last factorization's: the working
    /// sets of one step are factored one after another, and when the memory
    /// was the last factorization's, a set that needed no `δ_w` wiped it, so
    /// the next set started again from `first_delta_w` with ×100 growth. A
    /// head-only start went `1e-4 → 1e-2 → 1` at every one of 80 iterations
    /// of a crawl along the pitch bound, six factorizations each
    /// (BENCHMARKS.md, "The regularization's memory is the step's").
    pub fn remember_delta_w(&mut self, delta_w: f64) {
        self.last_delta_w = delta_w;
    }

    /// Forgets the regularization of earlier factorizations.
    pub fn reset(&mut self) {
        self.delta_floor = 0.0;
        self.last_delta_w = 0.0;
        self.delta_c = 0.0;
        self.factored = false;
    }

    /// The pattern.
    pub fn pattern(&self) -> &KktPattern {
        &self.sym.pattern
    }

    /// The row roles of the last assembly.
    pub fn roles(&self) -> &[RowRole] {
        &self.roles
    }

    /// Whether the last factorization succeeded (and nothing was assembled since).
    pub fn is_factored(&self) -> bool {
        self.factored
    }

    /// The `δ_c` of the last factorization.
    pub fn delta_c(&self) -> f64 {
        self.delta_c
    }

    /// Column `i` of `K` as if it were not pinned, without regularization: its
    /// off-diagonal entries `(row, value)` and its diagonal. `i` must be
    /// pinned in the last assembly.
    pub fn unpinned_column(&self, i: usize, out: &mut Vec<(usize, f64)>) -> f64 {
        debug_assert_eq!(self.roles[i], RowRole::Pinned);
        let p = &self.sym.pattern;
        out.clear();
        let range = p.touch_ptr[i]..p.touch_ptr[i + 1];
        for (&s, &j) in p.touching[range.clone()].iter().zip(&p.touch_other[range]) {
            out.push((j, self.unpinned[s]));
        }
        self.unpinned[p.diag_slot[i]]
    }

    /// Refactors the last assembly with the given regularization (no inertia
    /// control); whether its inertia is `(n, m, 0)`.
    pub fn factor_at(&mut self, delta_w: f64, delta_c: f64, settings: &InertiaSettings) -> bool {
        let (n, m) = (self.sym.pattern.n, self.sym.pattern.m);
        let i = self.factor(delta_w, delta_c, settings.tiny_pivot);
        self.factored = i.positive == n && i.negative == m && i.tiny == 0;
        self.factored
    }

    /// Refills `K` from Hessian and Jacobian values (NLP structure order) and the row roles.
    pub fn assemble(&mut self, hess: &[f64], jac: &[f64], roles: &[RowRole]) {
        let p = &self.sym.pattern;
        self.base.fill(0.0);
        for (v, &s) in hess.iter().zip(&p.hess_slot) {
            if s != NONE {
                self.base[s] += v;
            }
        }
        for (v, &s) in jac.iter().zip(&p.jac_slot) {
            self.base[s] += v;
        }
        // Saved before any is overwritten (a slot between two pinned rows is visited twice).
        for (i, &role) in roles.iter().enumerate() {
            if role == RowRole::Pinned {
                for &s in p.touching(i) {
                    self.unpinned[s] = self.base[s];
                }
                self.unpinned[p.diag_slot[i]] = self.base[p.diag_slot[i]];
            }
        }
        for (i, &role) in roles.iter().enumerate() {
            if role == RowRole::Pinned {
                for &s in p.touching(i) {
                    self.base[s] = 0.0;
                }
                self.base[p.diag_slot[i]] = if i < p.n { 1.0 } else { -1.0 };
            }
        }
        self.roles.copy_from_slice(roles);
        self.scale = self.base.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let slot = &self.sym.permuted.slot;
        for (i, sq) in self.row_square.iter_mut().enumerate() {
            let row = p.n + i;
            *sq = (p.col_ptr[row]..p.col_ptr[row + 1])
                .filter(|&e| p.row_idx[e] < p.n)
                .map(|e| self.base[slot[e]] * self.base[slot[e]])
                .sum();
        }
        self.factored = false;
    }

    fn factor(&mut self, delta_w: f64, delta_c: f64, tiny_pivot: f64) -> Inertia {
        self.delta_c = delta_c;
        self.delta_w = delta_w;
        let p = &self.sym.pattern;
        let dim = p.dim();
        // Column `k` of `P K Pᵀ` is row `fwd[k]` of `K`.
        let (base, roles, fwd) = (&self.base, &self.roles, &self.sym.fwd);
        let diagonal = |k: usize| {
            let i = fwd[k];
            regularized(base[p.diag_slot[i]], roles[i], i < p.n, delta_w, delta_c)
        };
        let ok = self
            .sym
            .supernodes
            .factor(base, diagonal, &mut self.l_values, &mut self.supernodal_tmp)
            .is_ok();
        // The scale of `K` without regularization: a large `δ_w` must not
        // make the (correctly signed, small) constraint pivots look singular.
        let scale = self.scale;
        if !ok {
            return Inertia {
                positive: 0,
                negative: 0,
                tiny: dim,
            };
        }
        // A variable's pivot is zero below `tiny_pivot · max|K|`. A constraint
        // row's pivot is its Schur complement `−J (H + δ_w)⁻¹ Jᵀ`, whose
        // natural size is the row's own `ρ = Σ_j J_j² / (|K_jj| + τ)` (τ a
        // floor for variables without curvature of their own): it is
        // zero below `ROW_ZERO · ρ`. (Against `max|K|`, the legitimately
        // small complements of badly scaled DEL rows — 1e-8 in a K with
        // entries up to 1e9 — counted as zero, δ_c went on and the
        // working-set rows no longer held.) With `δ_c` on, dependent rows
        // give pivots of about `−δ_c`: only pivots well below that count.
        let zero = tiny_pivot * scale;
        let floor = DIAGONAL_FLOOR * scale;
        let cap = if delta_c > 0.0 {
            1e-3 * delta_c
        } else {
            f64::INFINITY
        };
        let (n, p) = (self.sym.pattern.n, &self.sym.pattern);
        let mut inertia = Inertia {
            positive: 0,
            negative: 0,
            tiny: 0,
        };
        for i in 0..n {
            self.inv_diag[i] = 1.0 / (self.diagonal(i, p.diag_slot[i]).abs() + floor);
        }
        // Pivot `k` belongs to row `fwd[k]` of `K`.
        for (&s, &row) in self.sym.d_slots.iter().zip(&self.sym.fwd) {
            let d = self.l_values[s];
            let tiny = if row < n {
                zero.min(cap)
            } else if d.abs() > 2.0 * ROW_ZERO * self.row_square[row - n] / floor {
                // `ρ ≤ Σ_j J_j² / τ`: far above the threshold, `ρ` is not needed.
                0.0
            } else {
                let rho: f64 = (p.col_ptr[row]..p.col_ptr[row + 1])
                    .filter(|&e| p.row_idx[e] < n)
                    .map(|e| {
                        let j = self.base[self.sym.permuted.slot[e]];
                        j * j * self.inv_diag[p.row_idx[e]]
                    })
                    .sum();
                (ROW_ZERO * rho).min(cap)
            };
            if !d.is_finite() || d.abs() <= tiny {
                inertia.tiny += 1;
            } else if d > 0.0 {
                inertia.positive += 1;
            } else {
                inertia.negative += 1;
            }
        }
        inertia
    }

    /// Factors `K` with the smallest `δ_w` (IPOPT's rule) that gives inertia
    /// `(n, m, 0)`: `δ_w = 0` first (unless a floor is set), then from a third
    /// of the last step's ([`Kkt::remember_delta_w`]) or `first_delta_w`, growing.
    pub fn factor_with_inertia_control(
        &mut self,
        settings: &InertiaSettings,
    ) -> Result<Regularization, KktError> {
        let (n, m) = (self.sym.pattern.n, self.sym.pattern.m);
        let mut factorizations = 1;
        let mut delta_c = 0.0;
        let tp = settings.tiny_pivot;
        let good = |i: &Inertia| i.positive == n && i.negative == m && i.tiny == 0;
        let floor = self.delta_floor;
        let mut inertia = Inertia {
            positive: 0,
            negative: 0,
            tiny: 0,
        };
        if floor == 0.0 {
            inertia = self.factor(0.0, 0.0, tp);
            if inertia.tiny > 0 {
                delta_c = settings.delta_c;
                inertia = self.factor(0.0, delta_c, tp);
                factorizations += 1;
            }
        } else {
            factorizations = 0;
        }
        if floor == 0.0 && good(&inertia) {
            self.factored = true;
            return Ok(Regularization {
                delta_w: 0.0,
                delta_c,
                factorizations,
            });
        }
        let mut delta_w = if self.last_delta_w == 0.0 {
            settings.first_delta_w
        } else {
            (settings.decrease * self.last_delta_w).max(settings.min_delta_w)
        }
        .max(floor);
        loop {
            inertia = self.factor(delta_w, delta_c, tp);
            factorizations += 1;
            if good(&inertia) {
                self.factored = true;
                return Ok(Regularization {
                    delta_w,
                    delta_c,
                    factorizations,
                });
            }
            if inertia.tiny > 0 && delta_c == 0.0 {
                // Dependent constraint rows: retry this δ_w with δ_c on
                // before growing it (growing it first let δ_w ratchet up by
                // 8/3 per iteration on an `eua` strike, to 1e39).
                delta_c = settings.delta_c;
                continue;
            }
            delta_w *= if self.last_delta_w == 0.0 || 1e5 * self.last_delta_w < delta_w {
                settings.first_growth
            } else {
                settings.growth
            };
            if delta_w > settings.max_delta_w {
                return Err(KktError::Inertia {
                    delta_w,
                    positive: inertia.positive,
                    negative: inertia.negative,
                    n,
                    m,
                });
            }
        }
    }

    /// `y = K x` with the values as factored (regularization included).
    pub fn multiply(&self, x: &[f64], y: &mut [f64]) {
        let sym = &*self.sym;
        let (lower, fwd) = (&sym.permuted, &sym.fwd);
        let dim = fwd.len();
        // In faer's order: `x'_k = x_{fwd[k]}`, `(P K Pᵀ) x'`, `y_{fwd[k]} = y'_k`.
        let xp: Vec<f64> = fwd.iter().map(|&i| x[i]).collect();
        let mut yp = vec![0.0; dim];
        for c in 0..dim {
            // Column `c` of the lower triangle starts at its diagonal.
            let (ds, end) = (lower.col_ptr[c], lower.col_ptr[c + 1]);
            debug_assert_eq!(lower.row_idx[ds], c);
            let xc = xp[c];
            let mut acc = self.diagonal(fwd[c], ds) * xc;
            for (&r, &v) in lower.row_idx[ds + 1..end]
                .iter()
                .zip(&self.base[ds + 1..end])
            {
                yp[r] += v * xc;
                acc += v * xp[r];
            }
            yp[c] += acc;
        }
        for (&i, v) in fwd.iter().zip(&yp) {
            y[i] = *v;
        }
    }

    /// Solves `K x = b` in place with the last factorization and up to
    /// `refine` steps of iterative refinement.
    ///
    /// Refinement is against `K` *without* `δ_c`: a `δ_c` switched on for
    /// (nearly) dependent constraints then stabilizes the factorization
    /// without biasing the step away from `J d = −c`, as long as the
    /// unregularized system is solvable; refinement stops when the residual
    /// no longer decreases. With `δ_c` on it runs up to 10 steps: each gains
    /// only about `δ_c / |Schur complement|` (≈ 1e-3 on fish strikes), and
    /// with 3 the first step of a fish strike at N = 320 missed its
    /// working-set rows and fell back to the QP (9 iterations in 196 ms
    /// instead of 8 in 102 ms).
    pub fn solve(&mut self, b: &mut [f64], refine: usize) {
        debug_assert!(self.factored, "solve before a successful factorization");
        let rhs = b.to_vec();
        self.solve_raw(b);
        let steps = if self.delta_c > 0.0 {
            refine.max(10)
        } else {
            refine
        };
        self.refine(b, &rhs, steps);
    }

    /// Up to `steps` more steps of iterative refinement of `b ≈ K⁻¹ rhs`
    /// against the matrix without `δ_c`, while the residual falls.
    pub fn refine(&mut self, b: &mut [f64], rhs: &[f64], steps: usize) {
        let norm = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let mut r = vec![0.0; b.len()];
        let mut best = f64::INFINITY;
        for _ in 0..steps {
            self.multiply_unregularized_c(b, &mut r);
            for (ri, bi) in r.iter_mut().zip(rhs) {
                *ri = bi - *ri;
            }
            let res = norm(&r);
            if res >= best || res == 0.0 || res.is_nan() {
                break;
            }
            best = res;
            self.solve_raw(&mut r);
            for (x, dx) in b.iter_mut().zip(&r) {
                *x += dx;
            }
        }
    }

    /// `K_ii` as factored: the assembled diagonal (slot `s`) with `δ_w` or `−δ_c`.
    fn diagonal(&self, i: usize, s: usize) -> f64 {
        regularized(
            self.base[s],
            self.roles[i],
            i < self.sym.pattern.n,
            self.delta_w,
            self.delta_c,
        )
    }

    /// `y = K x` with `δ_w` but without `δ_c`.
    fn multiply_unregularized_c(&self, x: &[f64], y: &mut [f64]) {
        self.multiply(x, y);
        if self.delta_c > 0.0 {
            let p = &self.sym.pattern;
            for i in p.n..p.dim() {
                if self.roles[i] == RowRole::Active {
                    y[i] += self.delta_c * x[i];
                }
            }
        }
    }

    fn solve_raw(&mut self, b: &mut [f64]) {
        for (r, &i) in self.rhs.iter_mut().zip(&self.sym.fwd) {
            *r = b[i];
        }
        self.sym
            .supernodes
            .solve(&self.l_values, &mut self.rhs, &mut self.supernodal_tmp);
        for (r, &i) in self.rhs.iter().zip(&self.sym.fwd) {
            b[i] = *r;
        }
    }
}

/// A diagonal entry `v` of `K` as factored: `v + δ_w` for an active
/// variable, `v − δ_c` for an active constraint row, `v` if pinned.
fn regularized(v: f64, role: RowRole, variable: bool, delta_w: f64, delta_c: f64) -> f64 {
    if role != RowRole::Active {
        v
    } else if variable {
        v + delta_w
    } else {
        v - delta_c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nlp::JacobianBlock;

    /// Two variables with one dense Hessian block and `rows` dense constraint rows.
    fn two_variables(rows: usize) -> Structure {
        Structure {
            jacobian: vec![JacobianBlock {
                row0: 0,
                rows,
                cols: vec![0, 1],
            }],
            hessian: vec![vec![0, 1]],
        }
    }

    /// min ½(x0² − x1²) + … s.t. x0 + x1 = 1: H indefinite, reduced Hessian positive.
    #[test]
    fn inertia_control_accepts_an_indefinite_hessian_that_is_positive_on_the_null_space() {
        let structure = two_variables(1);
        let mut kkt = Kkt::new(2, 1, &structure).unwrap();
        // H = [[2, 0], [0, -1]]: on the null space of [1, 1] (direction (1, -1)) curvature 1 > 0.
        kkt.assemble(&[2.0, 0.0, 0.0, -1.0], &[1.0, 1.0], &[RowRole::Active; 3]);
        let reg = kkt
            .factor_with_inertia_control(&InertiaSettings::default())
            .unwrap();
        assert_eq!(reg.delta_w, 0.0);
        let mut b = vec![0.0, 0.0, 1.0];
        kkt.solve(&mut b, 1);
        // d0 + d1 = 1, 2 d0 + λ = 0, −d1 + λ = 0 → d0 = −1, d1 = 2, λ = 2.
        assert!(
            (b[0] + 1.0).abs() < 1e-14 && (b[1] - 2.0).abs() < 1e-14 && (b[2] - 2.0).abs() < 1e-14
        );
        // H = [[1, 0], [0, -3]]: curvature on the null space 1 − 3 < 0 → needs δ_w > 1.
        kkt.assemble(&[1.0, 0.0, 0.0, -3.0], &[1.0, 1.0], &[RowRole::Active; 3]);
        let reg = kkt
            .factor_with_inertia_control(&InertiaSettings::default())
            .unwrap();
        assert!(reg.delta_w > 1.0, "δ_w = {}", reg.delta_w);
    }

    /// The trials start from the step's memory ([`Kkt::remember_delta_w`]):
    /// a third of the last step's `δ_w`, growing ×8, also after a working set
    /// of the step needed none; without memory from `first_delta_w`, growing
    /// ×100; from a tiny memory ×8 up to 1e5 times it, then ×100.
    #[test]
    fn the_inertia_control_starts_from_the_last_steps_delta_w() {
        let structure = two_variables(1);
        let mut kkt = Kkt::new(2, 1, &structure).unwrap();
        let settings = InertiaSettings::default();
        // H = diag(1, −2.5), J = [1, 1]: the null-space curvature 2 δ_w − 1.5
        // is positive for δ_w > 0.75; H = diag(2, −1) needs no δ_w.
        let (concave, convex) = ([1.0, 0.0, 0.0, -2.5], [2.0, 0.0, 0.0, -1.0]);
        let factor = |kkt: &mut Kkt, hess: &[f64]| {
            kkt.assemble(hess, &[1.0, 1.0], &[RowRole::Active; 3]);
            kkt.factor_with_inertia_control(&settings).unwrap()
        };
        // No memory: 0, 1e-4, 1e-2, then 1.
        let reg = factor(&mut kkt, &concave);
        assert_eq!((reg.delta_w, reg.factorizations), (1e-4 * 100.0 * 100.0, 4));
        // The last step took 1.5: 0, 0.5, then 4; a set that needs none
        // between them does not wipe the memory.
        kkt.remember_delta_w(1.5);
        assert_eq!(factor(&mut kkt, &convex).delta_w, 0.0);
        let reg = factor(&mut kkt, &concave);
        assert_eq!(
            (reg.delta_w, reg.factorizations),
            (1.0 / 3.0 * 1.5 * 8.0, 3)
        );
        // The last step took 1e-9: ×8 seven times (to 7e-4, above 1e5 · 1e-9),
        // then ×100 twice.
        kkt.remember_delta_w(1e-9);
        let reg = factor(&mut kkt, &concave);
        let mut want = 1.0 / 3.0 * 1e-9;
        for _ in 0..7 {
            want *= 8.0;
        }
        want = want * 100.0 * 100.0;
        assert_eq!((reg.delta_w, reg.factorizations), (want, 11));
        // A reset forgets it.
        kkt.reset();
        assert_eq!(factor(&mut kkt, &concave).delta_w, 1e-4 * 100.0 * 100.0);
    }

    #[test]
    fn a_small_independent_row_is_not_taken_for_a_dependent_one() {
        // Two variables with curvatures 1e9 and 1, and one row on each with
        // coefficient 1e-5: Schur complements −1e-19 and −1e-10, far below
        // 1e-16 · max|K| = 1e-7 yet full-sized pivots for their rows.
        let structure = two_variables(2);
        let mut kkt = Kkt::new(2, 2, &structure).unwrap();
        let hess = [1e9, 0.0, 0.0, 1.0];
        // Independent rows: [1e-5 (x0), 0] and [0, 1e-5 (x1)].
        kkt.assemble(&hess, &[1e-5, 0.0, 0.0, 1e-5], &[RowRole::Active; 4]);
        let reg = kkt
            .factor_with_inertia_control(&InertiaSettings::default())
            .unwrap();
        assert_eq!((reg.delta_w, reg.delta_c), (0.0, 0.0));
        let mut b = vec![0.0, 0.0, 1e-5, -2e-5];
        kkt.solve(&mut b, 1);
        // J d = (1e-5, −2e-5) → d = (1, −2).
        assert!(
            (b[0] - 1.0).abs() < 1e-9 && (b[1] + 2.0).abs() < 1e-9,
            "{b:?}"
        );
        // Dependent rows (the same row twice) are still found: δ_c goes on.
        kkt.assemble(&hess, &[0.0, 1e-5, 0.0, 1e-5], &[RowRole::Active; 4]);
        let reg = kkt
            .factor_with_inertia_control(&InertiaSettings::default())
            .unwrap();
        assert!(reg.delta_c > 0.0, "{reg:?}");
    }

    #[test]
    fn refinement_corrects_a_poor_estimate_and_zero_steps_leave_it() {
        let structure = two_variables(1);
        let mut kkt = Kkt::new(2, 1, &structure).unwrap();
        kkt.assemble(&[2.0, 0.0, 0.0, -1.0], &[1.0, 1.0], &[RowRole::Active; 3]);
        kkt.factor_with_inertia_control(&InertiaSettings::default())
            .unwrap();
        let rhs = [0.0, 0.0, 1.0];
        // A poor estimate (not the solution (−1, 2, 2)): untouched by zero steps.
        let mut b = vec![0.5, 0.5, 0.0];
        kkt.refine(&mut b, &rhs, 0);
        assert_eq!(b, vec![0.5, 0.5, 0.0]);
        // One step solves for the correction; the second finds nothing left.
        kkt.refine(&mut b, &rhs, 2);
        for (x, want) in b.iter().zip([-1.0, 2.0, 2.0]) {
            assert!((x - want).abs() < 1e-14, "{b:?}");
        }
    }

    #[test]
    fn pinned_rows_prescribe_the_step() {
        let structure = two_variables(1);
        let mut kkt = Kkt::new(2, 1, &structure).unwrap();
        kkt.assemble(
            &[2.0, 1.0, 1.0, 2.0],
            &[1.0, 1.0],
            &[RowRole::Pinned, RowRole::Active, RowRole::Pinned],
        );
        kkt.factor_with_inertia_control(&InertiaSettings::default())
            .unwrap();
        let mut b = vec![0.0, -4.0, 0.0];
        kkt.solve(&mut b, 1);
        assert_eq!(b[0], 0.0);
        assert!((b[1] + 2.0).abs() < 1e-14);
        assert_eq!(b[2], 0.0);
    }

    /// A banded chain `x_0 … x_{n−1}` with a "terminal" row on the last
    /// variable and a "dense" variable coupled to every row (a free time step).
    fn chain(n: usize) -> Structure {
        let mut jacobian = vec![JacobianBlock {
            row0: 0,
            rows: 1,
            cols: vec![n - 2],
        }];
        for r in 1..n - 2 {
            jacobian.push(JacobianBlock {
                row0: r,
                rows: 1,
                cols: vec![r - 1, r, n - 1],
            });
        }
        let hessian = (0..n - 2).map(|j| vec![j, j + 1]).collect();
        Structure { jacobian, hessian }
    }

    #[test]
    fn constraint_rows_are_eliminated_after_their_variables() {
        let (n, m) = (400, 398);
        let pattern = KktPattern::new(n, m, &chain(n));
        let (fwd, inv) = saddle_point_ordering(&pattern).unwrap();
        let mut seen = vec![false; n + m];
        for &i in &fwd {
            assert!(!seen[i], "{i} twice");
            seen[i] = true;
        }
        assert!(seen.iter().all(|&s| s));
        assert_eq!(inv[fwd[5]], 5);
        // The terminal row (one variable) after x_38; every row after its
        // chain variables — the dense x_39 holds none back.
        assert!(inv[n] > inv[n - 2]);
        for r in 1..m {
            assert!(inv[n + r] > inv[r - 1] && inv[n + r] > inv[r], "row {r}");
        }
    }

    /// Every request's slot is its own `(row, col)` entry of `K`'s upper
    /// triangle, checked against a set of the entries built by brute force,
    /// on overlapping blocks, a block that repeats a variable, and a
    /// variable that no block names.
    #[test]
    fn every_request_gets_the_slot_of_its_entry_and_rows_are_sorted_once() {
        let (n, m) = (7, 3);
        let structure = Structure {
            jacobian: vec![
                JacobianBlock {
                    row0: 0,
                    rows: 2,
                    cols: vec![5, 0, 3],
                },
                JacobianBlock {
                    row0: 2,
                    rows: 1,
                    cols: vec![1, 6],
                },
            ],
            hessian: vec![vec![3, 1, 0], vec![0, 3, 5], vec![2, 2, 6]],
        };
        let p = KktPattern::new(n, m, &structure);
        let dim = n + m;
        let mut entries = std::collections::BTreeSet::new();
        for c in 0..dim {
            entries.insert((c, c));
        }
        for b in &structure.hessian {
            for &ga in b {
                for &gb in b {
                    entries.insert((ga.min(gb), ga.max(gb)));
                }
            }
        }
        for b in &structure.jacobian {
            for r in 0..b.rows {
                for &c in &b.cols {
                    entries.insert((c, n + b.row0 + r));
                }
            }
        }
        // The pattern is exactly those entries, column by column, rows ascending.
        let mut stored = Vec::new();
        for c in 0..dim {
            let rows = &p.row_idx[p.col_ptr[c]..p.col_ptr[c + 1]];
            assert!(rows.windows(2).all(|w| w[0] < w[1]), "column {c}: {rows:?}");
            stored.extend(rows.iter().map(|&r| (r, c)));
        }
        let mut expected: Vec<(usize, usize)> = entries.into_iter().collect();
        expected.sort_by_key(|&(r, c)| (c, r));
        assert_eq!(stored, expected);
        let at = |slot: usize| stored[slot];
        let mut k = 0;
        for b in &structure.hessian {
            for (a, &ga) in b.iter().enumerate() {
                for (bb, &gb) in b.iter().enumerate() {
                    if bb < a {
                        assert_eq!(p.hess_slot[k], NONE, "lower half, value {k}");
                    } else {
                        assert_eq!(at(p.hess_slot[k]), (ga.min(gb), ga.max(gb)), "value {k}");
                    }
                    k += 1;
                }
            }
        }
        let mut k = 0;
        for b in &structure.jacobian {
            for r in 0..b.rows {
                for &c in &b.cols {
                    assert_eq!(at(p.jac_slot[k]), (c, n + b.row0 + r));
                    k += 1;
                }
            }
        }
        for i in 0..dim {
            assert_eq!(at(p.diag_slot[i]), (i, i));
            // The off-diagonal slots touching i, with the other index.
            let mut touching: Vec<(usize, usize)> = p
                .touching(i)
                .iter()
                .zip(&p.touch_other[p.touch_ptr[i]..p.touch_ptr[i + 1]])
                .map(|(&s, &o)| (s, o))
                .collect();
            touching.sort_unstable();
            let mut expected: Vec<(usize, usize)> = (0..stored.len())
                .filter(|&s| stored[s].0 != stored[s].1 && (stored[s].0 == i || stored[s].1 == i))
                .map(|s| (s, stored[s].0 + stored[s].1 - i))
                .collect();
            expected.sort_unstable();
            assert_eq!(touching, expected, "row {i}");
        }
        // Variable 4 is in no block: its column holds the diagonal alone.
        assert_eq!(&p.row_idx[p.col_ptr[4]..p.col_ptr[5]], &[4]);
    }

    /// Columns whose rows lie far apart (sorted, not scanned) and columns of
    /// a band (scanned) come out the same: exactly the entries, rows ascending.
    #[test]
    fn far_apart_and_banded_rows_are_both_listed_in_order() {
        let (n, m) = (60, 2);
        let structure = Structure {
            jacobian: vec![JacobianBlock {
                row0: 0,
                rows: 2,
                cols: vec![45, 2, 44, 46],
            }],
            hessian: vec![vec![59, 0, 30], vec![12, 10, 11, 13]],
        };
        let p = KktPattern::new(n, m, &structure);
        let mut expected = std::collections::BTreeSet::new();
        for c in 0..n + m {
            expected.insert((c, c));
        }
        for b in &structure.hessian {
            for &ga in b {
                for &gb in b {
                    expected.insert((ga.max(gb), ga.min(gb)));
                }
            }
        }
        for r in 0..2 {
            for &c in &structure.jacobian[0].cols {
                expected.insert((n + r, c));
            }
        }
        // (column, row) in column order, rows ascending: the CSC order.
        let stored: Vec<(usize, usize)> = (0..n + m)
            .flat_map(|c| {
                p.row_idx[p.col_ptr[c]..p.col_ptr[c + 1]]
                    .iter()
                    .map(move |&r| (c, r))
            })
            .collect();
        assert_eq!(stored, expected.into_iter().collect::<Vec<_>>());
    }

    #[test]
    fn the_permuted_pattern_is_the_lower_triangle_of_p_k_pt() {
        let (n, m) = (60, 58);
        let pattern = KktPattern::new(n, m, &chain(n));
        let (_, inv) = saddle_point_ordering(&pattern).unwrap();
        let lower = PermutedPattern::new(&pattern, &inv);
        let dim = n + m;
        // Every slot of K lands on its permuted (row ≥ col) position, once.
        let mut hit = vec![false; pattern.nnz()];
        for c in 0..dim {
            for s in pattern.col_ptr[c]..pattern.col_ptr[c + 1] {
                let (a, b) = (inv[pattern.row_idx[s]], inv[c]);
                let (r, pc) = (a.max(b), a.min(b));
                let t = lower.slot[s];
                assert!(
                    lower.col_ptr[pc] <= t && t < lower.col_ptr[pc + 1],
                    "slot {s}"
                );
                assert_eq!(lower.row_idx[t], r);
                assert!(!hit[t]);
                hit[t] = true;
            }
        }
        assert!(hit.iter().all(|&h| h));
        // Rows sorted within columns, and the transpose is its upper triangle.
        for c in 0..dim {
            let rows = &lower.row_idx[lower.col_ptr[c]..lower.col_ptr[c + 1]];
            assert!(rows.windows(2).all(|w| w[0] < w[1]) && rows.iter().all(|&r| r >= c));
        }
        let (up_ptr, up_idx) = lower.upper();
        let mut count = 0;
        for c in 0..dim {
            for &r in &up_idx[up_ptr[c]..up_ptr[c + 1]] {
                assert!(r <= c);
                let col = &lower.row_idx[lower.col_ptr[r]..lower.col_ptr[r + 1]];
                assert!(col.binary_search(&c).is_ok());
                count += 1;
            }
        }
        assert_eq!(count, pattern.nnz());
    }

    #[test]
    fn a_terminal_row_on_one_variable_factors_without_a_zero_pivot() {
        // Plain AMD eliminates the terminal row (degree 1) first: a zero
        // pivot, `δ_c` switched on, and the multipliers spoiled.
        let (n, m) = (400, 398);
        let structure = chain(n);
        let mut kkt = Kkt::new(n, m, &structure).unwrap();
        let hess: Vec<f64> = (0..n - 2).flat_map(|_| [2.0, -0.5, -0.5, 2.0]).collect();
        let jac: Vec<f64> = std::iter::once(1.0)
            .chain((1..m).flat_map(|r| [1.0, -1.0, 0.1 * r as f64]))
            .collect();
        kkt.assemble(&hess, &jac, &vec![RowRole::Active; n + m]);
        let reg = kkt
            .factor_with_inertia_control(&InertiaSettings::default())
            .unwrap();
        assert_eq!((reg.delta_w, reg.delta_c), (0.0, 0.0));
        let b: Vec<f64> = (0..n + m).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut x = b.clone();
        kkt.solve(&mut x, 0);
        let mut r = vec![0.0; n + m];
        kkt.multiply(&x, &mut r);
        let err = r
            .iter()
            .zip(&b)
            .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
        let size = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(
            err < 1e-12 * 40.0 * size,
            "residual {err:.3e} without refinement (‖x‖∞ = {size:.3e})"
        );
    }
}
