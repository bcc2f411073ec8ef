//! Small vibrations of a flexible coil about an equilibrium (`hoop modes`; issue 18, item 5;
//! docs/expand.md "Modes of the deployed coil").
//!
//! About an equilibrium `x*` with segment tensions `σ*`, the linearised motion is
//! `M ü = −K u` on the tangent space of the length constraints, `G(x*) u = 0`, where
//! `K = −∂/∂x [F(x) − G(x)ᵀσ*]` at `x*`: the stiffness of every conservative force `F` (the
//! magnetic force at the scenario's current law, bending, contact, elastic segments) and the
//! geometric stiffness of the tensions. In mass-weighted coordinates `y = M^½ u` the modes are
//! the eigenpairs `Zᵀ M^-½ K M^-½ Z q = ω² q`, `Z` an orthonormal basis of the vectors
//! orthogonal to the constraint rows `M^-½ Gᵀ` and to the six rigid motions `M^½ r`; the mode
//! shape is `u = M^-½ Z q` (so `uᵀ M u = 1 kg m²`). Elastic segments count among the rows:
//! their stretch is condensed statically onto `Z` (their axial modes, orders above the
//! others, are left out), so that their stiffness `EA/L` stays out of the eigenproblem.
//!
//! The magnetic force is that of the run (seed §3.4.6, the consistent gradient of `L_h` or the
//! spline cutoff force): at constant current `F = ½ I² ∇L`, at persistent current the flux is
//! held, `I = Φ / L(x)`. `K` is its central difference (3N columns, each two O(N²)
//! evaluations of the magnetic force and two O(N) of the rest), symmetrised. The damping
//! (bending viscosity, shape damping, contact damping) is left out of the eigenproblem
//! (undamped modes); each mode reports its modal damping `uᵀ D u + c_s`, from the bending
//! viscosity's damping matrix `D` and the shape damping `c_s`.

use crate::error::{HoopError, Result};
use crate::magnetics::laws::CurrentMode;
use crate::mechanics::rod::{Frames, Rod};
use crate::mechanics::Mechanics;
use crate::system::flexible::ExpandModel;
use crate::Vec3;
use faer::linalg::solvers::Solve;
use faer::{Mat, Side};

/// The largest unbalanced force, relative to the force, of a state [`modes`] accepts as an
/// equilibrium (the deployed circle has 1e-13, a steady run's last state ~1e-6).
pub const MAX_RESIDUAL: f64 = 1e-3;

/// The largest memory [`modes`] takes for its dense matrices (GiB).
pub const MAX_DENSE_GIB: f64 = 8.0;

/// The memory of the dense matrices of `n` nodes (GiB): about five `3N × 3N` matrices of f64
/// (the stiffness twice, the orthogonal factor, the reduced matrix and its eigenvectors).
pub fn dense_memory_gib(n: usize) -> f64 {
    let dim = 3.0 * n as f64;
    5.0 * dim * dim * 8.0 / f64::from(1u32 << 30)
}

/// Which way a mode moves the coil.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeKind {
    /// Mostly in the coil's plane (radial and tangential).
    InPlane,
    /// Mostly normal to the coil's plane.
    OutOfPlane,
}

/// One mode of vibration.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Mode {
    /// Eigenvalue `ω²` (rad²/s²); negative: the equilibrium is unstable in this mode.
    pub eigenvalue_rad2_s2: f64,
    /// Frequency `√ω² / 2π` (Hz); 0 for an unstable mode.
    pub frequency_hz: f64,
    /// Growth rate `√(−ω²)` (1/s) of an unstable mode; 0 for a stable one.
    pub growth_rate_1_s: f64,
    /// Modal damping `c = uᵀ D u + c_s` over two (1/s): the rate at which a lightly damped
    /// mode's amplitude decays, from the bending viscosity's damping matrix `D`, the rod's twist
    /// viscosity (along the mode's condensed twist) and the shape damping `c_s` (couplings
    /// between modes through `D` neglected).
    pub decay_rate_1_s: f64,
    /// `c / 2ω`; 0 for a mode without a frequency.
    pub damping_ratio: f64,
    /// In or out of the coil's plane (the larger share of `Σ m |u|²`).
    pub kind: ModeKind,
    /// Share of `Σ m |u|²` normal to the coil's plane.
    pub out_of_plane_fraction: f64,
    /// Circumferential wavenumber: the harmonic of the node angle about the centroid that
    /// carries most of the mode's displacement.
    pub wavenumber: usize,
    /// Share of the mode's `Σ m |u|²` in that harmonic.
    pub wavenumber_share: f64,
    /// The rod's twist in the mode: the RMS angle of the segments' material frames over the RMS
    /// node displacement (rad/m); `None` for the centre-line without twist.
    pub twist_rad_per_m: Option<f64>,
    /// Mode shape per node (m per unit modal amplitude), mass-normalised: `Σ m_i |u_i|² = 1`.
    #[serde(skip)]
    pub shape: Vec<Vec3>,
}

/// The modes of a coil about one equilibrium.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ModesReport {
    /// Nodes.
    pub nodes: usize,
    /// Effective current `nI` of the linearisation (A).
    pub current_a: f64,
    /// Current law held during the vibration.
    pub current_mode: String,
    /// Mean radius of the equilibrium about its centroid (m).
    pub radius_m: f64,
    /// Mean segment tension at equilibrium (N): the multipliers of the inextensible segments,
    /// `EA` times the strain of the elastic ones.
    pub mean_tension_n: f64,
    /// RMS node force left unbalanced by the tensions at `x*` (N): how far `x*` is from an
    /// equilibrium.
    pub residual_force_n: f64,
    /// That residual over the RMS node force before the tensions balance it plus the bending
    /// force scale `EI/(R ℓ̄)` (`R = P/2π`, `ℓ̄ = P/N`).
    pub residual_rel: f64,
    /// Segments held at their length (inextensible).
    pub constrained_segments: usize,
    /// Degrees of freedom of the eigenproblem: `3N` less the segments (held or, elastic,
    /// condensed) and the 6 rigid motions.
    pub dofs: usize,
    /// Lowest modes, by eigenvalue.
    pub modes: Vec<Mode>,
    /// The equilibrium's nodes (m).
    #[serde(skip)]
    pub x: Vec<Vec3>,
}

/// The deployed circle of a coil: the polygon with the coil's segment lengths inscribed in a
/// circle in the z = 0 plane (radius `r` from `Σ_j 2 asin(L_j / 2r) = 2π`); an equilibrium of
/// the uniform coil by symmetry.
pub fn deployed_circle(mech: &Mechanics) -> Result<Vec<Vec3>> {
    let rest = &mech.rest;
    let n = rest.len();
    let lmax = rest.iter().cloned().fold(0.0, f64::max);
    if n < 3 || rest.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
        return Err(HoopError::param(
            "nodes",
            "a deployed circle needs at least 3 segments of positive length",
        ));
    }
    let perimeter: f64 = rest.iter().sum();
    let angle = |r: f64| -> f64 { rest.iter().map(|l| 2.0 * (l / (2.0 * r)).asin()).sum() };
    // the angle sum falls with r: bisect between the polygon's smallest radius and P/2π·1.1
    let (mut lo, mut hi) = (0.5 * lmax, perimeter / std::f64::consts::PI);
    if angle(lo) < 2.0 * std::f64::consts::PI {
        return Err(HoopError::param(
            "nodes",
            "one segment is longer than the rest of the coil: no inscribed circle",
        ));
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if angle(mid) > 2.0 * std::f64::consts::PI {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let r = 0.5 * (lo + hi);
    let mut phi: f64 = 0.0;
    Ok(rest
        .iter()
        .map(|l| {
            let p = Vec3::new(r * phi.cos(), r * phi.sin(), 0.0);
            phi += 2.0 * (l / (2.0 * r)).asin();
            p
        })
        .collect())
}

/// The deployed equilibrium at effective current `i_eff` (A): the [`deployed_circle`], and for
/// elastic segments that circle scaled about its centre until their tension balances the
/// magnetic and bending forces (secant iteration on the net radial force; the stretch is
/// `T/EA`, `T` the hoop tension).
pub fn equilibrium_circle(model: &ExpandModel, i_eff: f64) -> Result<Vec<Vec3>> {
    let mech = &model.mech;
    let x0 = deployed_circle(mech)?;
    if mech.compliance.iter().all(|a| *a == 0.0) || i_eff == 0.0 {
        return Ok(x0);
    }
    let flux = match model.mode {
        CurrentMode::Persistent => model.inductance(&x0)? * i_eff,
        CurrentMode::Constant => 0.0,
    };
    let n = x0.len() as f64;
    let c: Vec3 = x0.iter().sum::<Vec3>() / n;
    let at = |s: f64| -> Vec<Vec3> { x0.iter().map(|p| c + (p - c) * s).collect() };
    // the mean outward force per node (N)
    let radial = |s: f64| -> Result<f64> {
        let x = at(s);
        let mut f = magnetic(model, &x, i_eff, flux)?;
        add_local(mech, &x, &mut f);
        add_elastic(mech, &x, &mut f);
        Ok(f.iter()
            .zip(&x)
            .map(|(f, p)| f.dot(&(p - c).normalize()))
            .sum::<f64>()
            / n)
    };
    let (mut s0, mut g0) = (1.0, radial(1.0)?);
    let scale = g0.abs().max(f64::MIN_POSITIVE);
    let (mut s1, mut g1) = (1.0 + 1e-6, radial(1.0 + 1e-6)?);
    for _ in 0..50 {
        if g1.abs() <= 1e-10 * scale {
            return Ok(at(s1));
        }
        let s2 = s1 - g1 * (s1 - s0) / (g1 - g0);
        if !(s2.is_finite() && s2 > 0.0) {
            break;
        }
        (s0, g0) = (s1, g1);
        (s1, g1) = (s2, radial(s2)?);
    }
    Err(HoopError::param(
        "youngs_modulus",
        format!(
            "no equilibrium circle of the elastic coil at {i_eff} A: a net radial force of \
             {g1:.3e} N per node remains (too soft for the magnetic force?)"
        ),
    ))
}

/// The current the coil vibrates at: its supply's after every prescribed profile has ended.
pub fn final_current(model: &ExpandModel) -> f64 {
    let t = model.profiles_end().unwrap_or(0.0);
    model.supply_current(None, t)
}

/// The magnetic node force at `x` (N) at effective current `i_eff` (constant current) or
/// flux `flux` (persistent).
fn magnetic(model: &ExpandModel, x: &[Vec3], i_eff: f64, flux: f64) -> Result<Vec<Vec3>> {
    if i_eff == 0.0 {
        return Ok(vec![Vec3::zeros(); x.len()]);
    }
    let (l, unit) = model.unit_magnetics(x)?;
    let i = match model.mode {
        CurrentMode::Constant => i_eff,
        CurrentMode::Persistent => flux / l,
    };
    Ok(unit.into_iter().map(|g| g * (i * i)).collect())
}

/// Add the bending and contact forces at `x` (N) to `f`; the rod's with its frames at `x`
/// ([`Rod::start_frames`]).
fn add_local(mech: &Mechanics, x: &[Vec3], f: &mut [Vec3]) {
    match &mech.rod {
        Some(rod) => {
            let (frames, theta) = rod.start_frames(x);
            let mut tau = vec![0.0; x.len()];
            rod.add_forces(mech.ei, &mech.rest, &frames, x, &theta, f, &mut tau);
        }
        None => mech.add_bending_force(x, f),
    }
    mech.add_contact_force(x, f);
}

/// The rod's node forces (N) and segment torques (N m) at `x`, `theta` with the frames
/// `frames`, with the contact forces and the constrained segments' `−Gᵀσ`.
#[allow(clippy::too_many_arguments)]
fn rod_local(
    mech: &Mechanics,
    rod: &Rod,
    frames: &Frames,
    cons: &[usize],
    sigma: &[f64],
    x: &[Vec3],
    theta: &[f64],
) -> (Vec<Vec3>, Vec<f64>) {
    let n = x.len();
    let mut f = vec![Vec3::zeros(); n];
    let mut tau = vec![0.0; n];
    rod.add_forces(mech.ei, &mech.rest, frames, x, theta, &mut f, &mut tau);
    mech.add_contact_force(x, &mut f);
    add_tensions(x, cons, sigma, &mut f);
    (f, tau)
}

/// The pseudo-inverse of the symmetric `a`: eigenvalues below `1e-10` of the largest dropped
/// (a naturally straight isotropic rod spins its frames freely).
fn pseudo_inverse(a: &Mat<f64>) -> Result<Mat<f64>> {
    let n = a.nrows();
    let sym = Mat::<f64>::from_fn(n, n, |r, c| 0.5 * (a[(r, c)] + a[(c, r)]));
    let evd = sym
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| HoopError::param("modes", "the twist block's eigenvalues did not converge"))?;
    let (s, u) = (evd.S().column_vector(), evd.U());
    let top = (0..n).map(|k| s[k].abs()).fold(0.0, f64::max);
    let inv = Mat::<f64>::from_fn(n, n, |k, c| {
        if k == c && s[k].abs() > 1e-10 * top {
            1.0 / s[k]
        } else {
            0.0
        }
    });
    Ok(u * inv * u.transpose())
}

/// The elastic segments' tensions at `x`, `σ_j = (|e_j| − L_j)/α_j` (N; 0 for the
/// inextensible).
fn elastic_tensions(mech: &Mechanics, x: &[Vec3]) -> Vec<f64> {
    mech.constraint(x)
        .iter()
        .zip(&mech.compliance)
        .map(|(c, &a)| if a > 0.0 { c / a } else { 0.0 })
        .collect()
}

/// Add the elastic segments' tension forces at `x` (N) to `f`.
fn add_elastic(mech: &Mechanics, x: &[Vec3], f: &mut [Vec3]) {
    let all: Vec<usize> = (0..x.len()).collect();
    add_tensions(x, &all, &elastic_tensions(mech, x), f);
}

/// Add `−Gᵀσ` of the constrained segments `cons` (tension `σ`, N) to `f`.
fn add_tensions(x: &[Vec3], cons: &[usize], sigma: &[f64], f: &mut [Vec3]) {
    let n = x.len();
    for (&j, s) in cons.iter().zip(sigma) {
        let k = (j + 1) % n;
        let t = (x[k] - x[j]).normalize();
        f[j] += t * *s;
        f[k] -= t * *s;
    }
}

/// The rows of the length constraints of segments `cons` at `x`, by node: for each node the
/// (row, gradient block) pairs that touch it (row r: `−ê` at node `cons[r]`, `+ê` at the next).
fn constraint_rows(x: &[Vec3], cons: &[usize]) -> Vec<Vec<(usize, Vec3)>> {
    let n = x.len();
    let mut at_node: Vec<Vec<(usize, Vec3)>> = vec![Vec::new(); n];
    for (r, &j) in cons.iter().enumerate() {
        let k = (j + 1) % n;
        let e = (x[k] - x[j]).normalize();
        at_node[j].push((r, -e));
        at_node[k].push((r, e));
    }
    at_node
}

/// `G W Gᵀ` (dense, `rows` square) of the rows `at_node` ([`constraint_rows`]) with the node
/// weights `w`.
fn gram(at_node: &[Vec<(usize, Vec3)>], rows: usize, w: impl Fn(usize) -> f64) -> Mat<f64> {
    let mut a = Mat::<f64>::zeros(rows, rows);
    for (node, entries) in at_node.iter().enumerate() {
        for (r, gr) in entries {
            for (c, gc) in entries {
                a[(*r, *c)] += gr.dot(gc) * w(node);
            }
        }
    }
    a
}

/// The modes of `model` about the equilibrium `x` (m) at effective current `i_eff` (A): the
/// lowest `count` (all when fewer remain). Errors when `x` is degenerate or the model has rigid
/// coils beside the flexible one.
pub fn modes(model: &ExpandModel, x: &[Vec3], i_eff: f64, count: usize) -> Result<ModesReport> {
    modes_with(model, x, i_eff, count, &mut |_, _| {})
}

/// [`modes`], calling `progress(done, total)` after each column of the stiffness's
/// differences (the long part: `3N` columns, of O(N²) each with the current on).
pub fn modes_with(
    model: &ExpandModel,
    x: &[Vec3],
    i_eff: f64,
    count: usize,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<ModesReport> {
    modes_from(model, x, None, i_eff, count, progress)
}

/// [`modes_with`] about `x` with the rod's material frames `frames` (a run's state,
/// [`ExpandModel::rod_frames`]), its angles relaxed from them: the state's own twist, where the
/// twist has several equilibria on `x` (a tape with `EI₂ ≫ EI₁` may be turned either way at a
/// fold, or wound the hard way). Without them the twist is relaxed from the shape alone
/// ([`Rod::condensed`]). Ignored without the rod.
pub fn modes_from(
    model: &ExpandModel,
    x: &[Vec3],
    frames: Option<&Frames>,
    i_eff: f64,
    count: usize,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<ModesReport> {
    let mech = &model.mech;
    let n = x.len();
    if n != mech.len() || n < 4 {
        return Err(HoopError::param(
            "nodes",
            format!(
                "the equilibrium has {n} nodes, the coil {}; modes need at least 4",
                mech.len()
            ),
        ));
    }
    if !model.rigid.bodies.is_empty() {
        return Err(HoopError::param(
            "coil",
            "modes of a flexible coil with rigid coils beside it are not supported",
        ));
    }
    if count == 0 {
        return Err(HoopError::param("count", "ask for at least one mode"));
    }
    let gib = dense_memory_gib(n);
    if gib > MAX_DENSE_GIB {
        return Err(HoopError::param(
            "nodes",
            format!(
                "{n} nodes: the dense eigenproblem would take about {gib:.1} GiB (at most \
                 {MAX_DENSE_GIB} GiB, about 4900 nodes): use fewer nodes, \
                 the low modes converge fast (docs/expand.md)"
            ),
        ));
    }
    if !i_eff.is_finite() {
        return Err(HoopError::param(
            "current",
            format!("the effective current must be finite, got {i_eff}"),
        ));
    }
    if x.iter().any(|p| !p.iter().all(|c| c.is_finite())) {
        return Err(HoopError::param(
            "x",
            "the equilibrium has a non-finite node",
        ));
    }
    let flux = match model.mode {
        CurrentMode::Persistent if i_eff != 0.0 => model.inductance(x)? * i_eff,
        _ => 0.0,
    };
    let cons: Vec<usize> = (0..n).filter(|&j| mech.compliance[j] == 0.0).collect();
    let nc = cons.len();
    // tensions: least squares of G Gᵀ σ = G F
    let mut f0 = magnetic(model, x, i_eff, flux)?;
    // the rod's angles at their equilibrium on `x` (Newton on the torques, the nodes held)
    let lmin = mech.rest.iter().cloned().fold(f64::INFINITY, f64::min);
    let rod = match &mech.rod {
        Some(r) => {
            let (frames, theta) = relax_twist(mech, r, x, frames)?;
            let (f, _) = rod_local(mech, r, &frames, &[], &[], x, &theta);
            for (a, b) in f0.iter_mut().zip(f) {
                *a += b;
            }
            Some((r, frames, theta))
        }
        None => {
            add_local(mech, x, &mut f0);
            None
        }
    };
    add_elastic(mech, x, &mut f0);
    let at_node = constraint_rows(x, &cons);
    let ggt = gram(&at_node, nc, |_| 1.0);
    let mut gf = Mat::<f64>::zeros(nc, 1);
    for (node, entries) in at_node.iter().enumerate() {
        for (r, g) in entries {
            gf[(*r, 0)] += g.dot(&f0[node]);
        }
    }
    let sigma: Vec<f64> = if nc == 0 {
        Vec::new()
    } else {
        let llt = ggt.llt(Side::Lower).map_err(|_| {
            HoopError::param(
                "x",
                "the segment directions are degenerate (G Gᵀ is singular)",
            )
        })?;
        let s = llt.solve(&gf);
        (0..nc).map(|r| s[(r, 0)]).collect()
    };
    let mut res = f0.clone();
    add_tensions(x, &cons, &sigma, &mut res);
    let rms = |v: &[Vec3]| (v.iter().map(|p| p.norm_squared()).sum::<f64>() / n as f64).sqrt();
    let (residual_force_n, f_rms) = (rms(&res), rms(&f0));
    // against the force, or where it vanishes (a ring at zero current), against the bending
    // force scale at a node, EI/(R ℓ̄)
    let perimeter: f64 = mech.rest.iter().sum();
    let bend_scale = mech.ei * 2.0 * std::f64::consts::PI * n as f64 / (perimeter * perimeter);
    let residual_rel = residual_force_n / (f_rms + bend_scale).max(f64::MIN_POSITIVE);
    if residual_rel.is_nan() || residual_rel > MAX_RESIDUAL {
        return Err(HoopError::param(
            "x",
            format!(
                "not an equilibrium: the tensions leave {residual_force_n:.3e} N rms unbalanced, \
                 {residual_rel:.3e} of the force (at most {MAX_RESIDUAL:e}); modes about it would \
                 be meaningless (a run not yet steady?)"
            ),
        ));
    }

    // stiffness by central differences of F(x) − G(x)ᵀσ*. The local terms (bending, contact,
    // segments) at a step of 1e-6 of the shortest segment. The magnetic force, a sum of N
    // terms whose round-off would dominate such a step, at 1e-4 of it: the near/far blend of
    // its pairs is C² in `L_h` (magnetics::consistent), so the stiffness has kinks where a pair
    // crosses the blend's ends (on a regular N-gon the pairs four segments apart sit 10π²/N²
    // mean segment lengths inside its start, 9.4e-5 ℓ at N = 1024); the step trades that
    // against round-off (docs/expand.md: the degenerate pairs split by 8e-5 of ω at N = 1024).
    let dim = 3 * n;
    let mut k = Mat::<f64>::zeros(dim, dim);
    let local = |xp: &[Vec3]| -> Result<Vec<Vec3>> {
        let mut f = vec![Vec3::zeros(); n];
        add_local(mech, xp, &mut f);
        add_tensions(xp, &cons, &sigma, &mut f);
        Ok(f)
    };
    let mag = |xp: &[Vec3]| magnetic(model, xp, i_eff, flux);
    // (force, step δ (m)): K −= (F(x + δ) − F(x − δ)) / 2δ
    type Part<'a> = (&'a dyn Fn(&[Vec3]) -> Result<Vec<Vec3>>, f64);
    let mut parts: Vec<Part> = Vec::new();
    if rod.is_none() {
        parts.push((&local, 1e-6 * lmin));
    }
    if i_eff != 0.0 {
        parts.push((&mag, 1e-4 * lmin));
    }
    let mut xp = x.to_vec();
    let total = dim * parts.len() + rod.as_ref().map_or(0, |_| 4 * n);
    let mut done = 0;
    // the rod: its angles condensed statically (rotary inertia neglected), `θ = C u`
    let twist_map = match &rod {
        Some((r, frames, theta)) => {
            let (kc, c) =
                rod_stiffness(mech, r, frames, &cons, &sigma, x, theta, lmin, &mut |_| {
                    done += 1;
                    progress(done, total);
                })?;
            k += &kc;
            Some(c)
        }
        None => None,
    };
    for (part, delta) in parts {
        for col in 0..dim {
            let (node, c) = (col / 3, col % 3);
            xp[node][c] = x[node][c] + delta;
            let fp = part(&xp)?;
            xp[node][c] = x[node][c] - delta;
            let fm = part(&xp)?;
            xp[node][c] = x[node][c];
            let w = 1.0 / (2.0 * delta);
            for i in 0..n {
                for d in 0..3 {
                    k[(3 * i + d, col)] -= w * (fp[i][d] - fm[i][d]);
                }
            }
            done += 1;
            progress(done, total);
        }
    }

    // the elastic segments' geometric stiffness `(σ/|e|)(I − ê êᵀ)` exactly; their axial
    // stiffness `ê êᵀ/α` (EA/L, 1e8 N/m for the default tape) is condensed below instead: in
    // the eigenproblem it would bury the bending modes under its round-off
    let elas: Vec<usize> = (0..n).filter(|&j| mech.compliance[j] > 0.0).collect();
    let sig_e = elastic_tensions(mech, x);
    for &j in &elas {
        let kk = (j + 1) % n;
        let e = x[kk] - x[j];
        let len = e.norm();
        let t = e / len;
        let h = (nalgebra::Matrix3::identity() - t * t.transpose()) * (sig_e[j] / len);
        for (r, c, sg) in [(j, j, 1.0), (kk, kk, 1.0), (j, kk, -1.0), (kk, j, -1.0)] {
            for p in 0..3 {
                for q in 0..3 {
                    k[(3 * r + p, 3 * c + q)] += sg * h[(p, q)];
                }
            }
        }
    }

    // mass weighting, segment rows (inextensible, then elastic) and rigid motions
    let m = &mech.mass;
    let inv_sqrt: Vec<f64> = m.iter().map(|mi| 1.0 / mi.sqrt()).collect();
    for r in 0..dim {
        for c in 0..dim {
            let w = inv_sqrt[r / 3] * inv_sqrt[c / 3];
            k[(r, c)] *= w;
        }
    }
    let kw = Mat::<f64>::from_fn(dim, dim, |r, c| 0.5 * (k[(r, c)] + k[(c, r)]));
    drop(k);
    let mt: f64 = m.iter().sum();
    let xc: Vec3 = x.iter().zip(m).map(|(p, mi)| p * *mi).sum::<Vec3>() / mt;
    let ne = elas.len();
    let rows: Vec<usize> = cons.iter().chain(&elas).copied().collect();
    let nr = rows.len();
    let rows_at = constraint_rows(x, &rows);
    let mut a = Mat::<f64>::zeros(dim, nr + 6);
    for (node, entries) in rows_at.iter().enumerate() {
        for (r, g) in entries {
            for d in 0..3 {
                a[(3 * node + d, *r)] = g[d] * inv_sqrt[node];
            }
        }
    }
    for (i, p) in x.iter().enumerate() {
        let s = m[i].sqrt();
        for d in 0..3 {
            let mut e = Vec3::zeros();
            e[d] = 1.0;
            let rot = e.cross(&(p - xc));
            for q in 0..3 {
                a[(3 * i + q, nr + d)] = if q == d { s } else { 0.0 };
                a[(3 * i + q, nr + 3 + d)] = rot[q] * s;
            }
        }
    }
    let q = a.qr().compute_Q();
    let free = dim - nr - 6;
    let z = q.subcols(nr + 6, free).to_owned();
    let kz = &kw * &z;
    let mut kr = z.transpose() * &kz;
    // elastic segments: their stretch `p` along `Y` (the span of their rows `W Gᵀ = Y R`) is
    // condensed statically, `kr −= K_qp (K_pp + R α⁻¹ Rᵀ)⁻¹ K_pq`, `p = −(…)⁻¹ K_pq q`: the N
    // axial modes (ω² ~ 4EA/(ρℓ²), 1e10-1e11 rad²/s² here) are left out, an error O(ω²/that)
    let condensed = if ne > 0 {
        let y = q.subcols(nc, ne).to_owned();
        let wg = a.subcols(nc, ne);
        let r = y.transpose() * wg;
        let ky = &kw * &y;
        let mut kpp = y.transpose() * &ky;
        for i in 0..ne {
            for j in 0..ne {
                let mut sum = 0.0;
                for (l, &seg) in elas.iter().enumerate() {
                    sum += r[(i, l)] * r[(j, l)] / mech.compliance[seg];
                }
                kpp[(i, j)] += sum;
            }
        }
        let kpp = Mat::<f64>::from_fn(ne, ne, |r, c| 0.5 * (kpp[(r, c)] + kpp[(c, r)]));
        let kpq = y.transpose() * &kz;
        let llt = kpp.llt(Side::Lower).map_err(|_| {
            HoopError::param(
                "youngs_modulus",
                "the elastic segments' stiffness is not positive",
            )
        })?;
        let sol = llt.solve(&kpq);
        kr -= kpq.transpose() * &sol;
        Some((y, sol))
    } else {
        None
    };
    drop(q);
    let kr = Mat::<f64>::from_fn(free, free, |r, c| 0.5 * (kr[(r, c)] + kr[(c, r)]));
    let evd = kr
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| HoopError::param("modes", "the eigenvalue iteration did not converge"))?;
    let (s, u) = (evd.S().column_vector(), evd.U());

    // the coil's plane and node angles, for the labels
    let normal = crate::geometry::area_normal(x, xc);
    let e1 = {
        let r0 = x[0] - xc;
        let t = r0 - normal * normal.dot(&r0);
        if t.norm() > 0.0 {
            t.normalize()
        } else {
            normal.cross(&Vec3::x()).normalize()
        }
    };
    let e2 = normal.cross(&e1);
    let phi: Vec<f64> = x
        .iter()
        .map(|p| (p - xc).dot(&e2).atan2((p - xc).dot(&e1)))
        .collect();
    let radius_m = x.iter().map(|p| (p - xc).norm()).sum::<f64>() / n as f64;

    // the damping matrix of the bending viscosity (the shape damping adds c_s to every mode,
    // whose shape is M-orthogonal to the rigid motions)
    let visc = mech.damping_blocks(&mech.quintuples(x));
    let take = count.min(free);
    let mut out = Vec::with_capacity(take);
    for col in 0..take {
        let lam = s[col];
        let mut y = &z * u.col(col);
        if let Some((ye, sol)) = &condensed {
            y -= ye * (sol * u.col(col));
            y /= y.norm_l2();
        }
        let shape: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(y[3 * i], y[3 * i + 1], y[3 * i + 2]) * inv_sqrt[i])
            .collect();
        let (kind, oop, wn, share) = label(&shape, m, &phi, normal, e1, e2);
        // the rod's condensed twist in the mode, `θ = C u` (rad per unit modal amplitude)
        let twist: Option<Vec<f64>> = twist_map.as_ref().map(|cm| {
            (0..n)
                .map(|r| {
                    (0..n)
                        .map(|i| {
                            (0..3)
                                .map(|d| cm[(r, 3 * i + d)] * shape[i][d])
                                .sum::<f64>()
                        })
                        .sum()
                })
                .collect()
        });
        let c = visc
            .iter()
            .map(|(i, j, b)| shape[*i].dot(&(b * shape[*j])))
            .sum::<f64>()
            + mech.shape_damping
            + match (&rod, &twist) {
                (Some((r, frames, theta)), Some(th)) if r.twist_viscosity > 0.0 => {
                    twist_damping(mech, r, frames, (x, theta), (&shape, th))
                }
                _ => 0.0,
            };
        let omega = lam.max(0.0).sqrt();
        let twist_rad_per_m = twist.as_ref().map(|th| {
            let th2: f64 = th.iter().map(|t| t * t).sum();
            let u2: f64 = shape.iter().map(|v| v.norm_squared()).sum();
            (th2 / u2.max(f64::MIN_POSITIVE)).sqrt()
        });
        out.push(Mode {
            twist_rad_per_m,
            eigenvalue_rad2_s2: lam,
            frequency_hz: lam.max(0.0).sqrt() / (2.0 * std::f64::consts::PI),
            growth_rate_1_s: (-lam).max(0.0).sqrt(),
            decay_rate_1_s: 0.5 * c,
            damping_ratio: if omega > 0.0 { 0.5 * c / omega } else { 0.0 },
            kind,
            out_of_plane_fraction: oop,
            wavenumber: wn,
            wavenumber_share: share,
            shape,
        });
    }
    // the multipliers of the constrained segments and the elastic ones' EA strain
    let mut all_sigma = sig_e;
    for (&j, s) in cons.iter().zip(&sigma) {
        all_sigma[j] = *s;
    }
    let mean_tension_n = all_sigma.iter().sum::<f64>() / n as f64;
    Ok(ModesReport {
        nodes: n,
        current_a: i_eff,
        current_mode: match model.mode {
            CurrentMode::Constant => "constant",
            CurrentMode::Persistent => "persistent",
        }
        .into(),
        radius_m,
        mean_tension_n,
        residual_force_n,
        residual_rel,
        constrained_segments: nc,
        dofs: free,
        modes: out,
        x: x.to_vec(),
    })
}

/// The rod's frames at `x` (`given`, or [`Rod::start_frames`]) and its angles relaxed to
/// their equilibrium there ([`Rod::condensed`]).
fn relax_twist(
    mech: &Mechanics,
    rod: &Rod,
    x: &[Vec3],
    given: Option<&Frames>,
) -> Result<(Frames, Vec<f64>)> {
    let (_, theta, frames) = rod
        .condensed(mech.ei, &mech.rest, given, x)
        .map_err(|rms| {
            HoopError::param(
                "x",
                format!(
                "the rod's twist found no equilibrium on this state: {rms:.3e} N m rms of torque \
                 remain"
            ),
            )
        })?;
    Ok((frames, theta))
}

/// The twist viscosity's share of a mode's `uᵀDu` (1/s): `Σ_i (c_t/ℓ̄_i) (dm_i/dε)²` along the
/// mode, the nodes moving by `ε u` and the angles by `ε θ` (its condensed twist `θ = C u`), the
/// twist's rate by central differences at `ε` = 1e-6 of the largest displacement.
fn twist_damping(
    mech: &Mechanics,
    rod: &Rod,
    frames: &Frames,
    (x, theta): (&[Vec3], &[f64]),
    (shape, th): (&[Vec3], &[f64]),
) -> f64 {
    let n = x.len();
    let umax = shape.iter().map(|u| u.norm()).fold(0.0, f64::max);
    if umax <= 0.0 {
        return 0.0;
    }
    let eps = 1e-6 / umax;
    let at = |s: f64| {
        let xs: Vec<Vec3> = (0..n).map(|i| x[i] + shape[i] * s).collect();
        let ts: Vec<f64> = (0..n).map(|j| theta[j] + th[j] * s).collect();
        rod.twists(&mech.rest, frames, &xs, &ts)
    };
    let (p, m) = (at(eps), at(-eps));
    (0..n)
        .map(|i| {
            let rate = (p[i] - m[i]) / (2.0 * eps);
            rod.twist_viscosity / mech.node_length(i) * rate * rate
        })
        .sum()
}

/// The rod's stiffness on the nodes with its angles condensed, `K_xx − K_xθ K_θθ⁺ K_θx` (N/m,
/// `3N` square), and the angles' response `C = −K_θθ⁺ K_θx` (rad/m): central differences of
/// [`rod_local`] at 1e-6 of the shortest segment `lmin` (nodes) and 1e-6 rad (angles),
/// `step()` after each of the `4N` columns.
#[allow(clippy::too_many_arguments)]
fn rod_stiffness(
    mech: &Mechanics,
    rod: &Rod,
    frames: &Frames,
    cons: &[usize],
    sigma: &[f64],
    x: &[Vec3],
    theta: &[f64],
    lmin: f64,
    step: &mut dyn FnMut(usize),
) -> Result<(Mat<f64>, Mat<f64>)> {
    let n = x.len();
    let dim = 4 * n;
    let mut kf = Mat::<f64>::zeros(dim, dim);
    let (mut xp, mut tp) = (x.to_vec(), theta.to_vec());
    for col in 0..dim {
        let delta = if col < 3 * n { 1e-6 * lmin } else { 1e-6 };
        let at = |s: f64, xp: &mut Vec<Vec3>, tp: &mut Vec<f64>| {
            if col < 3 * n {
                xp[col / 3][col % 3] = x[col / 3][col % 3] + s;
            } else {
                tp[col - 3 * n] = theta[col - 3 * n] + s;
            }
            let r = rod_local(mech, rod, frames, cons, sigma, xp, tp);
            xp.copy_from_slice(x);
            tp.copy_from_slice(theta);
            r
        };
        let (fp, tap) = at(delta, &mut xp, &mut tp);
        let (fm, tam) = at(-delta, &mut xp, &mut tp);
        let w = 1.0 / (2.0 * delta);
        for i in 0..n {
            for d in 0..3 {
                kf[(3 * i + d, col)] = -w * (fp[i][d] - fm[i][d]);
            }
            kf[(3 * n + i, col)] = -w * (tap[i] - tam[i]);
        }
        step(col);
    }
    let kf = Mat::<f64>::from_fn(dim, dim, |r, c| 0.5 * (kf[(r, c)] + kf[(c, r)]));
    let ktt = kf.submatrix(3 * n, 3 * n, n, n).to_owned();
    let ktx = kf.submatrix(3 * n, 0, n, 3 * n).to_owned();
    let c = -(pseudo_inverse(&ktt)? * &ktx);
    let kc = kf.submatrix(0, 0, 3 * n, 3 * n).to_owned() + ktx.transpose() * &c;
    Ok((kc, c))
}

/// Kind, out-of-plane share, wavenumber and its share of a mode shape `u` (masses `m`, node
/// angles `phi` in the plane of `e1`, `e2` with normal `nrm`): the harmonic `n` of the
/// mass-weighted normal displacement (out of plane) or of the radial and tangential ones (in
/// plane) with the largest `|Σ m_i u_i e^{−i n φ_i}|²`.
fn label(
    u: &[Vec3],
    m: &[f64],
    phi: &[f64],
    nrm: Vec3,
    e1: Vec3,
    e2: Vec3,
) -> (ModeKind, f64, usize, f64) {
    let tot: f64 = u.iter().zip(m).map(|(v, mi)| mi * v.norm_squared()).sum();
    let oop: f64 = u
        .iter()
        .zip(m)
        .map(|(v, mi)| mi * v.dot(&nrm).powi(2))
        .sum::<f64>()
        / tot.max(f64::MIN_POSITIVE);
    let kind = if oop > 0.5 {
        ModeKind::OutOfPlane
    } else {
        ModeKind::InPlane
    };
    let comps: Vec<Vec<f64>> = match kind {
        ModeKind::OutOfPlane => vec![u.iter().map(|v| v.dot(&nrm)).collect()],
        ModeKind::InPlane => {
            let radial = |i: usize| e1 * phi[i].cos() + e2 * phi[i].sin();
            let tang = |i: usize| e2 * phi[i].cos() - e1 * phi[i].sin();
            vec![
                (0..u.len()).map(|i| u[i].dot(&radial(i))).collect(),
                (0..u.len()).map(|i| u[i].dot(&tang(i))).collect(),
            ]
        }
    };
    let n = u.len();
    let mut power = vec![0.0; n / 2 + 1];
    for (h, p) in power.iter_mut().enumerate() {
        for c in &comps {
            let (mut re, mut im) = (0.0, 0.0);
            for i in 0..n {
                let w = m[i].sqrt() * c[i];
                re += w * (h as f64 * phi[i]).cos();
                im -= w * (h as f64 * phi[i]).sin();
            }
            *p += re * re + im * im;
        }
    }
    let all: f64 = power.iter().sum();
    let (wn, best) = power
        .iter()
        .enumerate()
        .fold((0, 0.0), |b, (h, &p)| if p > b.1 { (h, p) } else { b });
    (kind, oop, wn, if all > 0.0 { best / all } else { 0.0 })
}

/// The reports at several currents (`runs`: the fraction of the scenario's current and its
/// report) as JSON, `[{"current_fraction": f, "report": {...}}, ...]` (`hoop modes --json`,
/// and `currents` of modes.json).
pub fn reports_json(runs: &[(f64, ModesReport)]) -> serde_json::Value {
    runs.iter()
        .map(|(frac, rep)| serde_json::json!({ "current_fraction": frac, "report": rep }))
        .collect()
}

/// Write the modes at several currents (`runs`: the fraction of the scenario's current and its
/// report) to `dir`: `modes.csv` (one row per mode and current; `twist_rad_per_m` empty
/// without the rod),
/// `modes.json` (the reports, `source` naming the scenario), `shapes.npy` (modes × nodes × 3,
/// the mass-normalised shapes in the csv's row order, m) and the ParaView series `modes.pvd` of
/// `mode_<c>_<k>.vtp` frames: the report's equilibrium with point data `mode`, the shape scaled to a
/// largest node displacement of 1 m (ParaView's Warp By Vector shows it).
pub fn write_modes(dir: &std::path::Path, runs: &[(f64, ModesReport)], source: &str) -> Result<()> {
    use crate::run::output::{io, write_json, write_pvd, write_vtp, NpyFrames};
    use std::fmt::Write as _;
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let mut csv = String::from(
        "current_fraction,current_a,mode,frequency_hz,eigenvalue_rad2_s2,growth_rate_1_s,\
         decay_rate_1_s,damping_ratio,kind,wavenumber,wavenumber_share,out_of_plane_fraction,\
         twist_rad_per_m\n",
    );
    let nodes = runs.first().map_or(0, |(_, r)| r.nodes);
    let mut npy = NpyFrames::open(&dir.join("shapes.npy"), nodes, 0)?;
    let mut frames = Vec::new();
    for (c, (frac, rep)) in runs.iter().enumerate() {
        for (k, m) in rep.modes.iter().enumerate() {
            let kind = match m.kind {
                ModeKind::InPlane => "in_plane",
                ModeKind::OutOfPlane => "out_of_plane",
            };
            // infallible: writing to a String
            let _ = writeln!(
                csv,
                "{frac},{},{},{:.10e},{:.10e},{:.10e},{:.6e},{:.6e},{kind},{},{:.6},{:.6},{}",
                rep.current_a,
                k + 1,
                m.frequency_hz,
                m.eigenvalue_rad2_s2,
                m.growth_rate_1_s,
                m.decay_rate_1_s,
                m.damping_ratio,
                m.wavenumber,
                m.wavenumber_share,
                m.out_of_plane_fraction,
                // empty without the rod
                m.twist_rad_per_m
                    .map_or(String::new(), |t| format!("{t:.6e}"))
            );
            npy.push(&m.shape)?;
            let umax = m.shape.iter().map(|u| u.norm()).fold(0.0, f64::max);
            let scale = if umax > 0.0 { 1.0 / umax } else { 0.0 };
            let shape: Vec<[f64; 3]> = m
                .shape
                .iter()
                .map(|u| [u.x * scale, u.y * scale, u.z * scale])
                .collect();
            let name = format!("mode_{}_{}.vtp", c + 1, k + 1);
            write_vtp(&dir.join(&name), &rep.x, &[("mode", shape)])?;
            frames.push(((c * rep.modes.len() + k + 1) as f64, name));
        }
    }
    let path = dir.join("modes.csv");
    std::fs::write(&path, csv).map_err(io(&path))?;
    write_pvd(&dir.join("modes.pvd"), &frames)?;
    write_json(
        &dir.join("modes.json"),
        &serde_json::json!({ "source": source, "currents": reports_json(runs) }),
    )
}

/// The equilibrium `x` (m) displaced along a mode `shape` to a largest node displacement of
/// `amplitude_m` (m), then brought back onto the inextensible segments' lengths by the
/// mass-weighted least correction (Gauss-Newton on `c(x + M⁻¹Gᵀμ) = 0`): the start of a
/// ring-down run whose first step is not a projection jump.
pub fn displaced(
    mech: &Mechanics,
    x: &[Vec3],
    shape: &[Vec3],
    amplitude_m: f64,
) -> Result<Vec<Vec3>> {
    let n = x.len();
    let umax = shape.iter().map(|u| u.norm()).fold(0.0, f64::max);
    if shape.len() != n || umax.is_nan() || umax <= 0.0 || !amplitude_m.is_finite() {
        return Err(HoopError::param(
            "shape",
            "a mode shape of the coil's nodes, not all zero, and a finite amplitude",
        ));
    }
    let mut y: Vec<Vec3> = x
        .iter()
        .zip(shape)
        .map(|(p, u)| p + u * (amplitude_m / umax))
        .collect();
    let cons: Vec<usize> = (0..n).filter(|&j| mech.compliance[j] == 0.0).collect();
    let nc = cons.len();
    if nc == 0 {
        return Ok(y);
    }
    let lmin = mech.rest.iter().cloned().fold(f64::INFINITY, f64::min);
    for _ in 0..20 {
        let c: Vec<f64> = cons
            .iter()
            .map(|&j| (y[(j + 1) % n] - y[j]).norm() - mech.rest[j])
            .collect();
        if c.iter().all(|v| v.abs() < 1e-14 * lmin) {
            break;
        }
        // G M⁻¹ Gᵀ μ = −c
        let inv = |node: usize| 1.0 / mech.mass[node];
        let at_node = constraint_rows(&y, &cons);
        let a = gram(&at_node, nc, inv);
        let b = Mat::<f64>::from_fn(nc, 1, |r, _| -c[r]);
        let llt = a
            .llt(Side::Lower)
            .map_err(|_| HoopError::param("shape", "the displaced segments are degenerate"))?;
        let mu = llt.solve(&b);
        for (node, entries) in at_node.iter().enumerate() {
            for (r, g) in entries {
                y[node] += g * (mu[(*r, 0)] * inv(node));
            }
        }
    }
    Ok(y)
}
