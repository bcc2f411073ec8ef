//! Anderson acceleration of a fixed-point iteration (Anderson 1965; Walker & Ni, SIAM J. Numer.
//! Anal. 49, 2011; "type II" in Fang & Saad 2009).
//!
//! The chord Newton iteration `z ← z + f(z)`, `f = −K⁻¹ r(z)` with a kept matrix `K`, converges
//! linearly at the rate of `I − K⁻¹J`. With the last `m` iterates and corrections, Anderson takes
//! `γ = argmin ‖W^½ (f_k − ΔF γ)‖₂` over the differences `ΔF_i = f_{i+1} − f_i` and steps to
//! `z_{k+1} = z_k + f_k − (ΔZ + ΔF) γ`. On a linear map with the whole history this is GMRES on
//! `K⁻¹J` (Walker & Ni); a window of `m` keeps much of that, so a rate near one from a matrix
//! a few steps old becomes a few iterations.

use std::collections::VecDeque;

/// The last iterate and correction, the differences of the last `depth` iterations, and the
/// weights `W` of the least-squares norm (per entry, squared units that make the entries
/// comparable).
pub struct Anderson {
    depth: usize,
    sqrt_w: Vec<f64>,
    last: Option<(Vec<f64>, Vec<f64>)>,
    /// Newest last: `(ΔZ_i + ΔF_i, W^½ ΔF_i)`.
    diffs: VecDeque<(Vec<f64>, Vec<f64>)>,
}

impl Anderson {
    /// A history of at most `depth` differences; `weights` (all > 0) weight the least-squares
    /// norm, `Σ wᵢ fᵢ²`.
    pub fn new(depth: usize, weights: Vec<f64>) -> Self {
        Anderson {
            depth,
            sqrt_w: weights.iter().map(|w| w.sqrt()).collect(),
            last: None,
            diffs: VecDeque::with_capacity(depth + 1),
        }
    }

    /// The next iterate from the iterate `z` and its correction `f` (plain `z + f` on the first
    /// call or with `depth` 0). Differences nearly dependent on newer ones (within 1e-10 of
    /// their length) are left out of the least squares.
    pub fn next(&mut self, z: &[f64], f: &[f64]) -> Vec<f64> {
        let n = z.len();
        let mut out: Vec<f64> = (0..n).map(|i| z[i] + f[i]).collect();
        if self.depth == 0 || self.sqrt_w.len() != n {
            return out;
        }
        if let Some((z0, f0)) = self.last.take() {
            if self.diffs.len() == self.depth {
                self.diffs.pop_front();
            }
            let step = (0..n).map(|j| z[j] - z0[j] + f[j] - f0[j]).collect();
            let col = (0..n).map(|j| self.sqrt_w[j] * (f[j] - f0[j])).collect();
            self.diffs.push_back((step, col));
        }
        self.last = Some((z.to_vec(), f.to_vec()));
        // modified Gram-Schmidt, newest first, QR of the kept columns: q orthonormal, r[c]
        // column c of R (upper triangular)
        let k = self.diffs.len();
        let mut q: Vec<Vec<f64>> = Vec::with_capacity(k);
        let mut r = vec![vec![0.0; k]; k];
        let mut kept = Vec::with_capacity(k);
        for (c, (_, col)) in self.diffs.iter().enumerate().rev() {
            let norm0 = dot(col, col).sqrt();
            let mut v = col.clone();
            let mut rc = vec![0.0; k];
            for (a, qa) in q.iter().enumerate() {
                let p = dot(qa, &v);
                rc[a] = p;
                for j in 0..n {
                    v[j] -= p * qa[j];
                }
            }
            let nv = dot(&v, &v).sqrt();
            if !nv.is_finite() || nv <= 1e-10 * norm0 {
                continue;
            }
            rc[q.len()] = nv;
            for x in v.iter_mut() {
                *x /= nv;
            }
            r[q.len()] = rc;
            q.push(v);
            kept.push(c);
        }
        if q.is_empty() {
            return out;
        }
        // γ = R⁻¹ Qᵀ W^½ f
        let wf: Vec<f64> = (0..n).map(|j| self.sqrt_w[j] * f[j]).collect();
        let qtf: Vec<f64> = q.iter().map(|qa| dot(qa, &wf)).collect();
        let m = q.len();
        let mut gamma = vec![0.0; m];
        for a in (0..m).rev() {
            let mut s = qtf[a];
            for (b, g) in gamma.iter().enumerate().skip(a + 1) {
                s -= r[b][a] * g;
            }
            gamma[a] = s / r[a][a];
        }
        if gamma.iter().any(|g| !g.is_finite()) {
            return out;
        }
        for (g, &c) in gamma.iter().zip(&kept) {
            let step = &self.diffs[c].0;
            for j in 0..n {
                out[j] -= g * step[j];
            }
        }
        out
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `A z = b` with a symmetric positive definite `A` (eigenvalues 1..100) and the chord
    /// matrix `K = 120 I`: the plain iteration contracts at `1 − 1/120` per step (2000-4000
    /// steps to 1e-10). Anderson of depth 5 is close to GMRES on `K⁻¹A`, whose rate for this
    /// spectrum is about `(√κ − 1)/(√κ + 1) = 9/11` (some 120 steps): it must take at most a
    /// fifth of the plain count.
    #[test]
    fn anderson_accelerates_a_slow_linear_iteration() {
        let n = 40;
        let lam: Vec<f64> = (0..n)
            .map(|i| 1.0 + 99.0 * i as f64 / (n - 1) as f64)
            .collect();
        // A = Q diag(lam) Qᵀ, Q a product of two Householder reflections
        let u: Vec<f64> = (0..n).map(|i| ((i * 7 + 3) % 11) as f64 - 5.0).collect();
        let v: Vec<f64> = (0..n).map(|i| ((i * 5 + 1) % 13) as f64 - 6.0).collect();
        let reflect = |w: &[f64], x: &mut Vec<f64>| {
            let s = 2.0 * dot(w, x) / dot(w, w);
            for i in 0..n {
                x[i] -= s * w[i];
            }
        };
        let apply = |x: &[f64]| -> Vec<f64> {
            let mut y = x.to_vec();
            reflect(&v, &mut y);
            reflect(&u, &mut y);
            for i in 0..n {
                y[i] *= lam[i];
            }
            reflect(&u, &mut y);
            reflect(&v, &mut y);
            y
        };
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let corr = |z: &[f64]| -> Vec<f64> {
            let az = apply(z);
            (0..n).map(|i| (b[i] - az[i]) / 120.0).collect()
        };
        let solve = |depth: usize| -> usize {
            let mut acc = Anderson::new(depth, vec![1.0; n]);
            let mut z = vec![0.0; n];
            for it in 0..100_000 {
                let f = corr(&z);
                if dot(&f, &f).sqrt() * 120.0 < 1e-10 {
                    return it;
                }
                z = acc.next(&z, &f);
            }
            usize::MAX
        };
        let plain = solve(0);
        let fast = solve(5);
        assert!(plain > 2000 && plain < 4000, "plain {plain}");
        assert!(fast * 5 < plain, "Anderson {fast} against plain {plain}");
    }

    /// The next iterate of a linear iteration on a 2-dimensional problem after two corrections
    /// is its exact solution (the differences span the space).
    #[test]
    fn anderson_solves_a_small_linear_problem_exactly() {
        // z ← z + f, f = b − A z with A = [[2, 1], [0, 3]]/4
        let corr = |z: &[f64]| -> Vec<f64> {
            vec![1.0 - (2.0 * z[0] + z[1]) / 4.0, 2.0 - 3.0 * z[1] / 4.0]
        };
        let mut acc = Anderson::new(3, vec![1.0, 4.0]);
        let mut z = vec![0.0, 0.0];
        for _ in 0..3 {
            let f = corr(&z);
            z = acc.next(&z, &f);
        }
        // exact: z1 = 8/3, z0 = (4 − 8/3)/2 = 2/3
        assert!(
            (z[0] - 2.0 / 3.0).abs() < 1e-12 && (z[1] - 8.0 / 3.0).abs() < 1e-12,
            "{z:?}"
        );
    }
}
