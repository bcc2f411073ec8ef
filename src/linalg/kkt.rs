//! Sparse symmetric saddle-point solves `[A Gᵀ; G 0] [v; μ] = [r; 0]` (A symmetric positive
//! definite) by faer's sparse LDLᵀ, for the Newton matrix of the Expand step
//! ([`crate::integrate`]).
//!
//! The matrix is indefinite, so the elimination order matters: each multiplier is eliminated
//! after at least one of the nodes its row touches, so its pivot is `−gᵀ S⁻¹ g < 0` (S a Schur
//! complement of A, positive definite) and never zero. The caller gives that order; for a chain
//! of nodes with constraints between neighbours it is the natural banded order, which keeps the
//! fill of a cyclic band O(N). The pattern, its sort and the symbolic factorisation are computed
//! once per run; each factorisation gathers the values into a kept buffer in the order faer's
//! own assembly (`SparseColMat::new_from_argsort`) sums them, so the sums are bit for bit
//! faer's, without the copy of the pattern and the fresh arrays per call.

use crate::error::{HoopError, Result};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::{LdltParams, LdltRegularization};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LdltRef, SymbolicCholesky,
    SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{Pair, SparseColMatRef, SymbolicSparseColMat, Triplet};
use faer::{Conj, MatMut, Par, Side, Spec};

/// A saddle-point system of fixed sparsity, factorised afresh at each call.
pub struct KktSolver {
    dim: usize,
    nnz_in: usize,
    /// Fingerprint of the triplets' (row, col) sequence: a changed pattern needs a new analysis.
    fingerprint: u64,
    /// Original index → elimination position.
    pos: Vec<usize>,
    pattern: SymbolicSparseColMat<usize>,
    /// The pattern's entries in faer's summation order: each an input triplet's index, or
    /// [`DIAGONAL`] for a structural diagonal entry; [`DUPLICATE`] set when it adds to the
    /// entry before it.
    gather: Vec<usize>,
    /// The matrix's values on `pattern` (upper triangle, position space).
    a_values: Vec<f64>,
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    buf: MemBuffer,
}

/// The flag of a [`KktSolver::gather`] entry summed into the previous one.
const DUPLICATE: usize = 1 << (usize::BITS - 1);
/// A [`KktSolver::gather`] entry of a structural zero on the diagonal.
const DIAGONAL: usize = DUPLICATE - 1;

/// The order in which faer sums the values of the entries `idx` into a compressed column matrix
/// (`SymbolicSparseColMat::try_new_from_indices`, faer 0.24): counted into columns in input
/// order, each column sorted by `(row, col)` with the standard unstable sort (deterministic:
/// the same comparisons give the same permutation), and an entry equal to its predecessor
/// flagged [`DUPLICATE`].
fn summation_order(ncols: usize, idx: &[Pair<usize, usize>]) -> Vec<usize> {
    let mut start = vec![0usize; ncols + 1];
    for p in idx {
        start[p.col + 1] += 1;
    }
    for c in 0..ncols {
        start[c + 1] += start[c];
    }
    let mut next = start.clone();
    let mut order = vec![0usize; idx.len()];
    for (i, p) in idx.iter().enumerate() {
        order[next[p.col]] = i;
        next[p.col] += 1;
    }
    for w in start.windows(2) {
        order[w[0]..w[1]].sort_unstable_by_key(|&i| (idx[i].row, idx[i].col));
    }
    let mut prev = (usize::MAX, usize::MAX);
    for o in order.iter_mut() {
        let rc = (idx[*o].row, idx[*o].col);
        if rc == prev {
            *o |= DUPLICATE;
        }
        prev = rc;
    }
    order
}

/// A multiply-rotate hash of the (row, col) sequence.
fn fingerprint(trip: &[Triplet<usize, usize, f64>]) -> u64 {
    trip.iter()
        .fold(0u64, |h, t| fingerprint_step(h, t.row, t.col))
}

/// One entry's step of [`fingerprint`].
#[inline]
fn fingerprint_step(h: u64, row: usize, col: usize) -> u64 {
    let w = ((row as u64) << 32) ^ col as u64;
    (h.rotate_left(5) ^ w).wrapping_mul(0x517c_c1b7_2722_0a95)
}

/// A matrix assembled entry by entry, `(row, col, value)`, duplicates summed: as triplets (the
/// first assembly, which [`KktSolver::new`] analyses) or as values alone ([`Values`], every
/// later one: a third of the memory traffic).
pub trait Entries {
    /// Empty, with room for `capacity` entries.
    fn reset(&mut self, capacity: usize);
    /// Append one entry.
    fn push(&mut self, row: usize, col: usize, val: f64);
    /// Append `s` times the 3x3 block `b` at rows `3r..3r+3`, columns `3c..3c+3`, row-major.
    fn push_block(&mut self, r: usize, c: usize, b: &nalgebra::Matrix3<f64>, s: f64) {
        for a in 0..3 {
            for bb in 0..3 {
                self.push(3 * r + a, 3 * c + bb, s * b[(a, bb)]);
            }
        }
    }
}

impl Entries for Vec<Triplet<usize, usize, f64>> {
    fn reset(&mut self, capacity: usize) {
        self.clear();
        self.reserve(capacity);
    }
    #[inline]
    fn push(&mut self, row: usize, col: usize, val: f64) {
        Vec::push(self, Triplet::new(row, col, val));
    }
}

/// The values of an assembly in order, with the fingerprint of its (row, col) sequence: enough
/// for [`KktSolver::factorize_values`] once the pattern is known.
#[derive(Debug, Clone, Default)]
pub struct Values {
    vals: Vec<f64>,
    hash: u64,
}

impl Entries for Values {
    fn reset(&mut self, capacity: usize) {
        self.vals.clear();
        self.vals.reserve(capacity);
        self.hash = 0;
    }
    #[inline]
    fn push(&mut self, row: usize, col: usize, val: f64) {
        self.hash = fingerprint_step(self.hash, row, col);
        self.vals.push(val);
    }
}

fn err(what: &str) -> HoopError {
    HoopError::solver(format!("sparse {what} failed"))
}

impl KktSolver {
    /// Symbolic analysis of the `dim × dim` matrix given (both triangles) by `trip`; `fwd[k]` is
    /// the original index eliminated k-th.
    pub fn new(dim: usize, fwd: &[usize], trip: &[Triplet<usize, usize, f64>]) -> Result<Self> {
        if fwd.len() != dim {
            return Err(err("ordering"));
        }
        let mut pos = vec![usize::MAX; dim];
        for (k, &i) in fwd.iter().enumerate() {
            if i >= dim || pos[i] != usize::MAX {
                return Err(err("ordering"));
            }
            pos[i] = k;
        }
        // the input triplets on or above the diagonal in position space: faer reads the upper
        // triangle
        let lower: Vec<usize> = (0..trip.len())
            .filter(|&k| pos[trip[k].row] <= pos[trip[k].col])
            .collect();
        // every diagonal entry in the pattern (the multipliers' are structurally zero)
        let idx: Vec<Pair<usize, usize>> = lower
            .iter()
            .map(|&k| Pair {
                row: pos[trip[k].row],
                col: pos[trip[k].col],
            })
            .chain((0..dim).map(|i| Pair { row: i, col: i }))
            .collect();
        let (pattern, _) = SymbolicSparseColMat::<usize>::try_new_from_indices(dim, dim, &idx)
            .map_err(|_| err("pattern"))?;
        // each entry's input triplet (or a diagonal zero), in faer's summation order
        let gather: Vec<usize> = summation_order(dim, &idx)
            .into_iter()
            .map(|o| {
                let (i, flag) = (o & !DUPLICATE, o & DUPLICATE);
                lower.get(i).map_or(DIAGONAL, |&k| k) | flag
            })
            .collect();
        if gather.iter().filter(|&&g| g & DUPLICATE == 0).count() != pattern.row_idx().len() {
            return Err(err("pattern"));
        }
        let a_values = vec![0.0; pattern.row_idx().len()];
        let symbolic = factorize_symbolic_cholesky(
            pattern.as_ref(),
            Side::Upper,
            SymmetricOrdering::Identity,
            // a narrow band: simplicial beats supernodal here (measured at N = 256)
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
                ..Default::default()
            },
        )
        .map_err(|_| err("symbolic LDLT"))?;
        let params: Spec<LdltParams, f64> = Default::default();
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, params),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        let buf = MemBuffer::try_new(req).map_err(|_| err("workspace"))?;
        let l_values = vec![0.0; symbolic.len_val()];
        Ok(Self {
            dim,
            nnz_in: trip.len(),
            fingerprint: fingerprint(trip),
            pos,
            pattern,
            gather,
            a_values,
            symbolic,
            l_values,
            buf,
        })
    }

    /// True when `values` were assembled with the size and (row, col) sequence this solver was
    /// built for.
    pub fn fits_values(&self, dim: usize, values: &Values) -> bool {
        self.dim == dim && self.nnz_in == values.vals.len() && self.fingerprint == values.hash
    }

    /// Factorise the matrix `assemble` writes (the same sequence of entries at every call) into
    /// the kept `values`, with the solver `kkt` when it fits and otherwise a new one, analysed
    /// from the assembly's triplets with the elimination order `order()` (a changed pattern,
    /// or the first use).
    pub fn factorize_kept(
        kkt: &mut Option<KktSolver>,
        values: &mut Values,
        dim: usize,
        order: impl Fn() -> Vec<usize>,
        assemble: impl Fn(&mut dyn Entries),
    ) -> Result<()> {
        assemble(values);
        if let Some(k) = kkt.as_mut().filter(|k| k.fits_values(dim, values)) {
            return k.factorize_values(values);
        }
        let mut t = Vec::new();
        assemble(&mut t);
        let mut k = KktSolver::new(dim, &order(), &t)?;
        k.factorize(&t)?;
        *kkt = Some(k);
        Ok(())
    }

    /// Factorise the matrix with the values of `trip` (same assembly order as at construction).
    pub fn factorize(&mut self, trip: &[Triplet<usize, usize, f64>]) -> Result<()> {
        if trip.len() != self.nnz_in {
            return Err(err("assembly"));
        }
        self.factorize_with(|k| trip[k].val)
    }

    /// Factorise the matrix with the assembly `values` ([`Self::fits_values`]).
    pub fn factorize_values(&mut self, values: &Values) -> Result<()> {
        if values.vals.len() != self.nnz_in {
            return Err(err("assembly"));
        }
        self.factorize_with(|k| values.vals[k])
    }

    /// Factorise the matrix whose `k`-th input entry has the value `val(k)`.
    fn factorize_with(&mut self, val: impl Fn(usize) -> f64) -> Result<()> {
        // faer's `new_from_argsort` sum, in its order: `a[s] = v₀`, then `a[s] += v₁, …`
        let mut s = usize::MAX;
        for &g in &self.gather {
            let k = g & !DUPLICATE;
            let v = if k == DIAGONAL { 0.0 } else { val(k) };
            if g & DUPLICATE != 0 {
                self.a_values[s] += v;
            } else {
                s = s.wrapping_add(1);
                self.a_values[s] = v;
            }
        }
        let a = SparseColMatRef::<'_, usize, f64>::new(self.pattern.as_ref(), &self.a_values);
        let stack = MemStack::new(&mut self.buf);
        self.symbolic
            .factorize_numeric_ldlt::<f64>(
                &mut self.l_values,
                a,
                Side::Upper,
                LdltRegularization::default(),
                Par::Seq,
                stack,
                Default::default(),
            )
            .map_err(|_| err("LDLT (zero pivot)"))?;
        Ok(())
    }

    /// Solve `A x = rhs` with the last factorisation (unpivoted: the callers are Newton
    /// iterations and an error estimate, which need no refinement).
    pub fn solve(&mut self, rhs: &[f64]) -> Result<Vec<f64>> {
        let x = self.solve_permuted(rhs);
        if x.iter().any(|v| !v.is_finite()) {
            return Err(err("solve (singular matrix)"));
        }
        Ok(x)
    }

    /// Apply the factorisation to `rhs` (original indices).
    fn solve_permuted(&mut self, rhs: &[f64]) -> Vec<f64> {
        let n = self.dim;
        let mut y = vec![0.0; n];
        for (i, v) in rhs.iter().enumerate() {
            y[self.pos[i]] = *v;
        }
        let ldlt = LdltRef::<'_, usize, f64>::new(&self.symbolic, &self.l_values);
        let stack = MemStack::new(&mut self.buf);
        ldlt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut y, n, 1),
            Par::Seq,
            stack,
        );
        (0..n).map(|i| y[self.pos[i]]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of 6 unit masses in 1-D, coupled springs, with constraints x_{i+1} = x_i
    /// (cyclic): the solution is the mean-preserving projection.
    #[test]
    fn solves_a_cyclic_saddle_point_system() {
        let n = 6;
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 2.0 + i as f64 * 0.1));
            let j = (i + 1) % n;
            t.push(Triplet::new(i, j, -0.3));
            t.push(Triplet::new(j, i, -0.3));
        }
        // constraints between neighbours, all but one (independent rows)
        let rows: Vec<usize> = (0..n - 1).collect();
        for (r, &i) in rows.iter().enumerate() {
            let j = i + 1;
            for (node, s) in [(i, -1.0), (j, 1.0)] {
                t.push(Triplet::new(n + r, node, s));
                t.push(Triplet::new(node, n + r, s));
            }
        }
        let dim = n + rows.len();
        let mut fwd = Vec::new();
        for i in 0..n {
            fwd.push(i);
            if i >= 1 {
                fwd.push(n + i - 1);
            }
        }
        let rhs: Vec<f64> = (0..dim)
            .map(|k| if k < n { (k as f64).sin() } else { 0.0 })
            .collect();
        let mut s = KktSolver::new(dim, &fwd, &t).unwrap();
        s.factorize(&t).unwrap();
        let x = s.solve(&rhs).unwrap();
        let mut r = rhs.clone();
        for e in &t {
            r[e.row] -= e.val * x[e.col];
        }
        assert!(r.iter().all(|v| v.abs() < 1e-13), "{r:?}");
        assert!((1..n).all(|i| (x[i] - x[0]).abs() < 1e-13));
    }

    /// The kept-buffer assembly sums duplicates bit for bit as faer's `new_from_argsort` does
    /// (values whose sum depends on the order: a different order would show in the last bits).
    #[test]
    fn gathered_values_are_faers_sums_bit_for_bit() {
        let dim = 40;
        let mut t = Vec::new();
        let mut h: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = || {
            h ^= h << 13;
            h ^= h >> 7;
            h ^= h << 17;
            h
        };
        for _ in 0..2000 {
            let (r, c) = (
                (next() % dim as u64) as usize,
                (next() % dim as u64) as usize,
            );
            let v = (next() % 1_000_003) as f64 * 1e-3 + 1e-9 * (next() % 997) as f64;
            t.push(Triplet::new(r, c, v));
            t.push(Triplet::new(c, r, v));
        }
        let fwd: Vec<usize> = (0..dim).rev().collect();
        let mut s = KktSolver::new(dim, &fwd, &t).unwrap();
        s.factorize(&t).unwrap();
        let idx: Vec<Pair<usize, usize>> = (0..t.len())
            .filter(|&k| s.pos[t[k].row] <= s.pos[t[k].col])
            .map(|k| Pair {
                row: s.pos[t[k].row],
                col: s.pos[t[k].col],
            })
            .chain((0..dim).map(|i| Pair { row: i, col: i }))
            .collect();
        let vals: Vec<f64> = (0..t.len())
            .filter(|&k| s.pos[t[k].row] <= s.pos[t[k].col])
            .map(|k| t[k].val)
            .chain(std::iter::repeat_n(0.0, dim))
            .collect();
        let (pattern, order) =
            SymbolicSparseColMat::<usize>::try_new_from_indices(dim, dim, &idx).unwrap();
        let a = faer::sparse::SparseColMat::<usize, f64>::new_from_argsort(pattern, &order, &vals)
            .unwrap();
        assert_eq!(a.symbolic().row_idx(), s.pattern.row_idx());
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(a.val()), bits(&s.a_values));
    }
}
