//! How the O(N²) magnetic sums are evaluated: directly, or by the tree code
//! ([`super::fmm`]) with a tolerance on the far field, or chosen by size (`Auto`).
//!
//! Scenario keys (top level): `summation = "auto" | "direct" | "tree"` and
//! `summation_tolerance` (relative RMS error of the summed far field, default 1e-6); see
//! [`Summation::from_keys`].

use super::fmm::TreeParams;

/// Default relative RMS tolerance of the tree's far field.
pub const DEFAULT_TOLERANCE: f64 = 1e-6;

/// The summation method of the magnetic sums.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Summation {
    /// The tree above a size measured per kind of sum (the crossover), direct below.
    Auto {
        /// Relative RMS error of the summed far field when the tree is used.
        tolerance: f64,
    },
    /// Every pair exactly (O(N²)): the reference, bit for bit the functions without `_with`.
    Direct,
    /// The tree code at any size.
    Tree {
        /// Relative RMS error of the summed far field.
        tolerance: f64,
    },
    /// The tree code with explicit expansion order, opening angle and leaf size (for studies
    /// of the tree itself; the tolerance variants choose these).
    Explicit(TreeParams),
}

impl Default for Summation {
    fn default() -> Self {
        Summation::Auto {
            tolerance: DEFAULT_TOLERANCE,
        }
    }
}

/// The scenario's `summation` key: how the magnetic sums are evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SumMethod {
    /// The tree above the measured crossover of each kind of sum, direct below (default).
    #[default]
    Auto,
    /// Every pair exactly (O(N²)).
    Direct,
    /// The tree at every size.
    Tree,
}

/// The kind of sum, for the `Auto` crossover.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SumKind {
    /// The consistent model's inductance and gradient (N segments × N segments).
    Consistent,
    /// The cutoff (or neighbour) self-force's far field (order · N targets × N segments).
    SelfForce,
    /// Coil on coil: force, mutual inductance, fields at points (targets × source segments).
    Mutual,
}

impl SumKind {
    /// Interactions (targets × sources) above which `Auto` takes the tree, measured on the
    /// 2-core machine (tree report; `cargo bench --bench tree`, `tests/tree.rs` tune): the
    /// consistent gradient with its AVX-512 direct kernel is faster by tree from N ≈ 4096-6000
    /// (2048: direct 9-10 ms, tree 12-20 ms; 4096: 34-45 vs 25-51 ms; 8192: 139-165 vs
    /// 46-99 ms), the cutoff self-force (order 2) from N ≈ 3000 (2048: 16 vs 21 ms; 4096:
    /// 48 vs 33 ms). Coil-on-coil sums have no near-window quadrature to share the cost, so
    /// they switch later (not measured separately).
    pub fn crossover_pairs(self) -> f64 {
        match self {
            SumKind::Consistent => 6000.0 * 6000.0,
            SumKind::SelfForce => 2.0 * 3072.0 * 3072.0,
            SumKind::Mutual => 2.0 * 4096.0 * 4096.0,
        }
    }
}

impl Summation {
    /// The tree at tolerance `tol`.
    pub fn tree(tol: f64) -> Self {
        Summation::Tree { tolerance: tol }
    }

    /// From the keys as text: `method` "auto" | "direct" | "tree", optional tolerance.
    pub fn from_keys(method: &str, tolerance: Option<f64>) -> Result<Self, String> {
        let m = match method {
            "auto" => SumMethod::Auto,
            "direct" => SumMethod::Direct,
            "tree" => SumMethod::Tree,
            _ => {
                return Err(format!(
                    "summation = \"{method}\": expected \"auto\", \"direct\" or \"tree\""
                ))
            }
        };
        Summation::from_method(m, tolerance).map_err(|(k, why)| format!("{k}: {why}"))
    }

    /// From the scenario's `summation` and `summation_tolerance` keys; the error names the key
    /// (a tolerance outside (0, 1), or one given with `"direct"`, which has no tolerance).
    pub fn from_method(
        method: SumMethod,
        tolerance: Option<f64>,
    ) -> Result<Self, (&'static str, String)> {
        if let Some(t) = tolerance {
            if !(t.is_finite() && t > 0.0 && t < 1.0) {
                return Err((
                    "summation_tolerance",
                    format!("must be a relative error in (0, 1), got {t}"),
                ));
            }
            if method == SumMethod::Direct {
                return Err((
                    "summation_tolerance",
                    "has no effect with summation = \"direct\" (every pair is summed exactly); \
                     remove it or choose \"auto\" or \"tree\""
                        .into(),
                ));
            }
        }
        let tolerance = tolerance.unwrap_or(DEFAULT_TOLERANCE);
        Ok(match method {
            SumMethod::Auto => Summation::Auto { tolerance },
            SumMethod::Direct => Summation::Direct,
            SumMethod::Tree => Summation::Tree { tolerance },
        })
    }

    /// What a sum of `targets × sources` interactions of `kind` uses, for summaries and logs:
    /// `"direct"` or `"tree (tolerance 1e-6)"`.
    pub fn describe(&self, kind: SumKind, targets: usize, sources: usize) -> String {
        match (self, self.resolve(kind, targets, sources)) {
            (_, None) => "direct".into(),
            (Summation::Auto { tolerance } | Summation::Tree { tolerance }, Some(_)) => {
                format!("tree (tolerance {tolerance:e})")
            }
            (_, Some(p)) => format!(
                "tree (order {}, opening angle {}, leaf {})",
                p.order, p.theta, p.leaf
            ),
        }
    }

    /// The tree parameters for a sum of `targets × sources` interactions of `kind`, or `None`
    /// for direct summation.
    pub fn resolve(&self, kind: SumKind, targets: usize, sources: usize) -> Option<TreeParams> {
        match *self {
            Summation::Direct => None,
            Summation::Tree { tolerance } => Some(TreeParams::for_tolerance(tolerance, kind)),
            Summation::Explicit(p) => Some(p),
            Summation::Auto { tolerance } => {
                if (targets as f64) * (sources as f64) >= kind.crossover_pairs() {
                    Some(TreeParams::for_tolerance(tolerance, kind))
                } else {
                    None
                }
            }
        }
    }
}

impl std::str::FromStr for Summation {
    type Err = String;
    /// "auto", "direct", "tree" (default tolerance), or "tree:1e-8" / "auto:1e-8".
    fn from_str(s: &str) -> Result<Self, String> {
        match s.split_once(':') {
            Some((m, t)) => {
                let tol = t
                    .parse::<f64>()
                    .map_err(|_| format!("`{s}`: the tolerance after ':' is not a number"))?;
                Summation::from_keys(m, Some(tol))
            }
            None => Summation::from_keys(s, None),
        }
    }
}
