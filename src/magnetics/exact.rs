//! Closed-form references for circular filament loops (seed §3.1.1, §3.4.6).
//!
//! These are the analytic results the numerical kernels are validated against:
//!
//! - complete elliptic integrals `K(m)`, `E(m)` by the arithmetic-geometric mean;
//! - the on-axis field of a loop (seed §3.1.1) and its full off-axis field `(B_ρ, B_z)`;
//! - Maxwell's mutual inductance of two coaxial loops and the axial force between them;
//! - the self-inductance and hoop tension of a thin ring of finite wire (bundle) radius, and
//!   the filament cutoff length `l = (a/2) e^{3/4}` that makes the cut-off Biot-Savart
//!   self-force (seed §3.4.6) reproduce that hoop tension.
//!
//! All quantities are SI: metres, amperes (total ampere-turns of a winding bundle), tesla,
//! henry, newton. The functions are plain `f64` references: preconditions (positive finite
//! radii, field points off the wire) are documented and checked with `debug_assert!` only.
//!
//! Geometry convention: a loop of radius `R` lies in the plane `z = 0`, centred on the `z`
//! axis, and a positive current circulates counter-clockwise seen from `+z` (right-handed
//! about `+z`), so its field at the centre points along `+z`.
//!
//! Near the axis (and far from the loop) the textbook elliptic-integral expressions for `B_ρ`
//! and `M` suffer catastrophic cancellation of order `1/m²`; here the cancelling combinations
//! are evaluated from their hypergeometric series for small `m`, so the results keep full
//! relative precision all the way to the axis and to the dipole limit.

use std::f64::consts::PI;

use crate::MU0;

/// Parameter `m` below which the cancelling combinations of `K` and `E` are summed from their
/// power series instead of being formed from `K(m)` and `E(m)`.
const SERIES_MAX_M: f64 = 0.5;

/// Complete elliptic integrals of the first and second kind, `(K(m), E(m))`, with parameter
/// `m = k²` (dimensionless):
///
/// `K(m) = ∫₀^{π/2} dθ / √(1 − m sin²θ)`,  `E(m) = ∫₀^{π/2} √(1 − m sin²θ) dθ`.
///
/// Computed by the arithmetic-geometric mean: with `a₀ = 1`, `b₀ = √(1 − m)`, `c₀ = √m`,
/// `a_{n+1} = (a_n + b_n)/2`, `b_{n+1} = √(a_n b_n)`, `c_{n+1} = c_n² / (4 a_{n+1})`,
///
/// `K = π / (2 a_∞)`,  `E = K (1 − Σ_{n≥0} 2^{n−1} c_n²)`,
///
/// to about `1e-15` relative. Precondition: `m ≤ 1` (intended range `[0, 1)`; negative `m`
/// also works). At `m = 1` it returns `(∞, 1)`; `m > 1` or NaN gives NaN.
pub fn ellip_k_e(m: f64) -> (f64, f64) {
    debug_assert!(m <= 1.0, "ellip_k_e: parameter m = {m} must be <= 1");
    k_e_with_complement(m, 1.0 - m)
}

/// `(K(m), E(m))` given both `m` and its complement `mc = 1 − m`, so that callers who know
/// `1 − m` accurately (near the wire, where `m → 1`) do not lose it to rounding.
fn k_e_with_complement(m: f64, mc: f64) -> (f64, f64) {
    if mc.is_nan() || m.is_nan() || mc < 0.0 {
        return (f64::NAN, f64::NAN);
    }
    if mc == 0.0 {
        return (f64::INFINITY, 1.0);
    }
    let mut a = 1.0_f64;
    let mut b = mc.sqrt();
    let mut c2 = m; // c_n²
    let mut weight = 0.5; // 2^{n-1}
    let mut sum = weight * c2;
    for _ in 0..64 {
        if c2.abs() <= (f64::EPSILON * a) * (f64::EPSILON * a) {
            break;
        }
        let a_next = 0.5 * (a + b);
        let b_next = (a * b).sqrt();
        // c_{n+1} = (a_n − b_n)/2 = c_n² / (4 a_{n+1}), so c_{n+1}² = c_n⁴ / (16 a_{n+1}²).
        c2 = c2 * c2 / (16.0 * a_next * a_next);
        a = a_next;
        b = b_next;
        weight *= 2.0;
        sum += weight * c2;
    }
    let k = PI / (2.0 * a);
    (k, k * (1.0 - sum))
}

/// Coefficients `c_n = [(1/2)_n / n!]²` of `K(m) = (π/2) Σ c_n mⁿ`,
/// `E(m) = (π/2) Σ c_n mⁿ / (1 − 2n)`, driven through a closure so the reduced series below
/// share one recurrence. `coef(n, c_n, c_{n−1})` gives the `mⁿ` coefficient (over `π/2`) of
/// the combination; the result is `(π/2) Σ_{n≥2} coef_n m^{n−2}`.
fn reduced_series(m: f64, coef: impl Fn(f64, f64, f64) -> f64) -> f64 {
    let mut c_prev = 0.25; // c_1
    let mut sum = 0.0;
    let mut power = 1.0; // m^{n-2}
    for n in 2..400 {
        let nf = n as f64;
        let ratio = (2.0 * nf - 1.0) / (2.0 * nf);
        let c_n = c_prev * ratio * ratio;
        let term = coef(nf, c_n, c_prev) * power;
        sum += term;
        if term.abs() <= 1e-17 * sum.abs() {
            break;
        }
        power *= m;
        c_prev = c_n;
    }
    0.5 * PI * sum
}

/// `G(m) / m²` with `G(m) = (2 − m) K(m) − 2 E(m) = (π/16) m² + O(m³)` (mutual inductance).
fn g_reduced(m: f64, mc: f64) -> f64 {
    if m < SERIES_MAX_M {
        // g_n = 4n c_n/(2n−1) − c_{n−1}
        reduced_series(m, |n, c_n, c_prev| 4.0 * n * c_n / (2.0 * n - 1.0) - c_prev)
    } else {
        let (k, e) = k_e_with_complement(m, mc);
        ((1.0 + mc) * k - 2.0 * e) / (m * m)
    }
}

/// `D(m) / m²` with `D(m) = (2 − m) E(m) − 2 (1 − m) K(m) = (3π/16) m² + O(m³)` (radial field).
fn d_reduced(m: f64, mc: f64) -> f64 {
    if m < SERIES_MAX_M {
        // d_n = c_{n−1} (4n−5)/(2n−3) − 4n c_n/(2n−1)
        reduced_series(m, |n, c_n, c_prev| {
            c_prev * (4.0 * n - 5.0) / (2.0 * n - 3.0) - 4.0 * n * c_n / (2.0 * n - 1.0)
        })
    } else {
        let (k, e) = k_e_with_complement(m, mc);
        ((1.0 + mc) * e - 2.0 * mc * k) / (m * m)
    }
}

/// Axial field (tesla) of a circular filament loop on its own axis (seed §3.1.1):
///
/// `B_z = μ0 I R² / (2 (R² + x²)^{3/2})`,
///
/// with `radius_m` = `R` (m, > 0), `current_a` = `I` the total ampere-turns (A), and `x_m` the
/// signed axial distance from the loop plane (m). Positive for a positive (right-handed about
/// `+z`) current.
pub fn loop_on_axis_field(radius_m: f64, current_a: f64, x_m: f64) -> f64 {
    debug_assert!(
        radius_m > 0.0 && radius_m.is_finite(),
        "loop radius must be > 0"
    );
    let s2 = radius_m * radius_m + x_m * x_m;
    MU0 * current_a * radius_m * radius_m / (2.0 * s2 * s2.sqrt())
}

/// Field `(B_ρ, B_z)` (tesla) of a circular filament loop of radius `radius` (m, > 0) in the
/// plane `z = 0`, carrying `current` (total ampere-turns, A, right-handed about `+z`), at the
/// cylindrical point `(rho, z)` (m, `rho ≥ 0`). With `P = (R + ρ)² + z²`,
/// `Q = (R − ρ)² + z²`, `m = k² = 4 R ρ / P` (so `1 − m = Q/P`):
///
/// `B_z = μ0 I / (2π √P) [ K(m) + (R² − ρ² − z²)/Q · E(m) ]`,
///
/// `B_ρ = μ0 I z / (2π ρ √P) [ −K(m) + (R² + ρ² + z²)/Q · E(m) ]`.
///
/// The `B_ρ` bracket equals `D(m) / (2 (1 − m))` with `D = (2 − m)E − 2(1 − m)K = O(m²)`;
/// `D` is summed from its series for small `m`, giving
/// `B_ρ = μ0 I R z m (D/m²) / (π P^{3/2} (1 − m))`, which is regular on the axis:
/// at `ρ = 0` the result is exactly `B_ρ = 0` and `B_z` = [`loop_on_axis_field`]; near the
/// axis `B_ρ → 3 μ0 I R² z ρ / (4 (R² + z²)^{5/2})`. Precondition: the point is not on the
/// wire (`Q > 0`), where the filament field diverges.
pub fn loop_radial_field(radius: f64, current: f64, rho: f64, z: f64) -> (f64, f64) {
    debug_assert!(
        radius > 0.0 && radius.is_finite(),
        "loop radius must be > 0"
    );
    debug_assert!(rho >= 0.0, "cylindrical radius rho must be >= 0");
    let p = (radius + rho) * (radius + rho) + z * z;
    let q = (radius - rho) * (radius - rho) + z * z;
    debug_assert!(q > 0.0, "field point lies on the wire");
    let m = 4.0 * radius * rho / p;
    let mc = q / p;
    let (k, e) = k_e_with_complement(m, mc);
    let sqrt_p = p.sqrt();
    let b_z =
        MU0 * current / (2.0 * PI * sqrt_p) * (k + (radius * radius - rho * rho - z * z) / q * e);
    let b_rho = MU0 * current * radius * z * m * d_reduced(m, mc) / (PI * p * sqrt_p * mc);
    (b_rho, b_z)
}

/// Mutual inductance (henry) of two coaxial circular filament loops of radii `r1`, `r2`
/// (m, > 0) whose planes are an axial distance `d` (m) apart (Maxwell's formula):
///
/// `M = μ0 √(r1 r2) [ (2/k − k) K(k²) − (2/k) E(k²) ]`,  `k² = 4 r1 r2 / ((r1 + r2)² + d²)`.
///
/// The bracket equals `((2 − m)K − 2E)/k` with `m = k²`; that combination is `(π/16) m²`
/// to leading order and is summed from its series for small `m`, so the far limit
/// `M → μ0 π r1² r2² / (2 d³)` is reproduced without cancellation.
/// Precondition: the loops do not coincide (`r1 ≠ r2` or `d ≠ 0`).
pub fn coaxial_mutual_inductance(r1: f64, r2: f64, d: f64) -> f64 {
    debug_assert!(r1 > 0.0 && r1.is_finite(), "loop radius r1 must be > 0");
    debug_assert!(r2 > 0.0 && r2.is_finite(), "loop radius r2 must be > 0");
    let p = (r1 + r2) * (r1 + r2) + d * d;
    let q = (r1 - r2) * (r1 - r2) + d * d;
    debug_assert!(q > 0.0, "coincident loops have no finite mutual inductance");
    let m = 4.0 * r1 * r2 / p;
    let mc = q / p;
    // G/k = m^{3/2} (G/m²)
    MU0 * (r1 * r2).sqrt() * m * m.sqrt() * g_reduced(m, mc)
}

/// Axial force (newton) on coaxial loop 2 (radius `r2`, current `i2`, plane `z = d`) from
/// loop 1 (radius `r1`, current `i1`, plane `z = 0`); radii in m (> 0), `d` in m, currents in
/// ampere-turns.
///
/// **Sign convention:** the return value is `F_z` on loop 2, with both currents positive when
/// they circulate in the same (right-handed) sense about `+z`. Same-sense currents attract, so
/// `F_z < 0` for `d > 0` and `i1 i2 > 0`; opposite currents (`i1 i2 < 0`) repel. The force on
/// loop 1 is `−F_z` (Newton's third law).
///
/// Derivation: `F = i2 ∮ dl × B₁` with `dl = φ̂ r2 dφ` and `φ̂ × ρ̂ = −ẑ` gives
/// `F_z = −2π r2 i2 B_ρ(ρ = r2, z = d)` (see [`loop_radial_field`]), i.e. with
/// `k² = m = 4 r1 r2 / ((r1 + r2)² + d²)`:
///
/// `F_z = −μ0 i1 i2 d k / (2 √(r1 r2)) [ −K(m) + (r1² + r2² + d²)/((r1 − r2)² + d²) · E(m) ]`,
///
/// which equals `i1 i2 ∂M/∂d` of [`coaxial_mutual_inductance`], and tends to the dipole limit
/// `F_z → −3 μ0 m1 m2 / (2π d⁴)` (`m = I π r²`) for `d ≫ r`.
/// Precondition: the loops do not coincide.
pub fn coaxial_force(r1: f64, r2: f64, d: f64, i1: f64, i2: f64) -> f64 {
    debug_assert!(r2 > 0.0 && r2.is_finite(), "loop radius r2 must be > 0");
    let (b_rho, _) = loop_radial_field(r1, i1, r2, d);
    -2.0 * PI * r2 * i2 * b_rho
}

/// Self-inductance (henry) of a thin circular ring of radius `radius` (m) made of wire (or a
/// winding bundle) of radius `wire_radius` (m, `0 < a ≪ R`) with current spread uniformly
/// over the cross-section:
///
/// `L = μ0 R (ln(8R/a) − 2 + Y/2)`, `Y = 1/2`, i.e. `L = μ0 R (ln(8R/a) − 7/4)`.
pub fn ring_self_inductance(radius: f64, wire_radius: f64) -> f64 {
    debug_assert!(
        radius > 0.0 && radius.is_finite(),
        "ring radius must be > 0"
    );
    debug_assert!(
        wire_radius > 0.0 && wire_radius.is_finite(),
        "wire radius must be > 0"
    );
    MU0 * radius * ((8.0 * radius / wire_radius).ln() - 1.75)
}

/// Hoop tension (newton) in a thin ring of radius `radius` (m) and wire radius `wire_radius`
/// (m) carrying `current` (ampere-turns), from the virtual work of the magnetic energy
/// `L I²/2` at constant current with the wire radius held fixed:
///
/// `T = (I²/2) (dL/dR) / (2π) = μ0 I² / (4π) (ln(8R/a) − 3/4)`.
///
/// Positive = tension (the ring wants to expand).
pub fn ring_hoop_tension(radius: f64, wire_radius: f64, current: f64) -> f64 {
    debug_assert!(
        radius > 0.0 && radius.is_finite(),
        "ring radius must be > 0"
    );
    debug_assert!(
        wire_radius > 0.0 && wire_radius.is_finite(),
        "wire radius must be > 0"
    );
    MU0 * current * current / (4.0 * PI) * ((8.0 * radius / wire_radius).ln() - 0.75)
}

/// Filament cutoff length (m) for wire radius `wire_radius` = `a` (m, > 0):
///
/// `l = (a/2) e^{3/4}`.
///
/// The Biot-Savart self-field of a filament ring of radius `R` at a point of the ring,
/// excluding the arc `|s − s'| < l`, is exactly
/// `B = μ0 I / (4π R) · (−ln tan(l / (4R)))`, which is `μ0 I / (4π R) ln(4R/l)` to leading
/// order in `l/R`. The outward force per length `I B` then gives the hoop tension
/// `T = I B R = μ0 I² / (4π) ln(4R/l)`; equating this with [`ring_hoop_tension`]
/// `μ0 I² / (4π) (ln(8R/a) − 3/4)` gives `ln(4R/l) = ln(8R/a) − 3/4`, i.e. the `l` above,
/// independent of `R` (seed §3.4.6).
pub fn cutoff_length(wire_radius: f64) -> f64 {
    debug_assert!(
        wire_radius > 0.0 && wire_radius.is_finite(),
        "wire radius must be > 0"
    );
    0.5 * wire_radius * 0.75_f64.exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
    }

    #[test]
    fn elliptic_known_values() {
        let (k, e) = ellip_k_e(0.0);
        assert_eq!(k, PI / 2.0);
        assert_eq!(e, PI / 2.0);
        let (k, e) = ellip_k_e(0.5);
        assert!(rel(k, 1.854_074_677_301_371_9) < 1e-15, "K(0.5) = {k}");
        assert!(rel(e, 1.350_643_881_047_675_5) < 1e-15, "E(0.5) = {e}");
        let (k, e) = ellip_k_e(0.99);
        assert!(rel(k, 3.695_637_362_989_874_7) < 2e-15, "K(0.99) = {k}");
        assert!(rel(e, 1.015_993_545_025_224) < 2e-15, "E(0.99) = {e}");
        let (k, e) = ellip_k_e(1.0);
        assert!(k.is_infinite());
        assert_eq!(e, 1.0);
    }

    #[test]
    fn elliptic_legendre_relation() {
        // E K' + E' K − K K' = π/2 for m' = 1 − m.
        for &m in &[1e-6, 0.1, 0.3, 0.5, 0.7, 0.9, 0.999] {
            let (k, e) = ellip_k_e(m);
            let (kp, ep) = ellip_k_e(1.0 - m);
            let lhs = e * kp + ep * k - k * kp;
            assert!(rel(lhs, PI / 2.0) < 1e-14, "m = {m}: {lhs}");
        }
    }

    #[test]
    fn series_and_direct_branches_agree() {
        for &m in &[0.3, 0.45, 0.5, 0.55] {
            let mc = 1.0 - m;
            let (k, e) = ellip_k_e(m);
            let g_direct = ((1.0 + mc) * k - 2.0 * e) / (m * m);
            let d_direct = ((1.0 + mc) * e - 2.0 * mc * k) / (m * m);
            let g_ser =
                reduced_series(m, |n, c_n, c_prev| 4.0 * n * c_n / (2.0 * n - 1.0) - c_prev);
            let d_ser = reduced_series(m, |n, c_n, c_prev| {
                c_prev * (4.0 * n - 5.0) / (2.0 * n - 3.0) - 4.0 * n * c_n / (2.0 * n - 1.0)
            });
            assert!(
                rel(g_ser, g_direct) < 1e-13,
                "G m={m}: {g_ser} vs {g_direct}"
            );
            assert!(
                rel(d_ser, d_direct) < 1e-13,
                "D m={m}: {d_ser} vs {d_direct}"
            );
        }
        assert!(rel(g_reduced(1e-12, 1.0), PI / 16.0) < 1e-11);
        assert!(rel(d_reduced(1e-12, 1.0), 3.0 * PI / 16.0) < 1e-11);
    }

    #[test]
    fn on_axis_field_matches_elliptic_field() {
        let (r, i) = (0.7, 123.0);
        for &z in &[-2.0, -0.3, 0.0, 0.1, 0.7, 5.0] {
            let (b_rho, b_z) = loop_radial_field(r, i, 0.0, z);
            assert_eq!(b_rho, 0.0);
            let b_axis = loop_on_axis_field(r, i, z);
            assert!(rel(b_z, b_axis) < 1e-14, "z = {z}: {b_z} vs {b_axis}");
        }
        // Centre of the loop: μ0 I / (2R).
        assert!(rel(loop_on_axis_field(r, i, 0.0), MU0 * i / (2.0 * r)) < 1e-15);
    }

    #[test]
    fn near_axis_radial_field_is_accurate() {
        let (r, i) = (1.0, 10.0);
        for &z in &[0.2, 1.0, 3.0] {
            for &rho in &[1e-9, 1e-6, 1e-4] {
                let (b_rho, _) = loop_radial_field(r, i, rho, z);
                let s2: f64 = r * r + z * z;
                let approx = 3.0 * MU0 * i * r * r * z * rho / (4.0 * s2.powf(2.5));
                // Next correction is O(ρ²/(R² + z²)).
                assert!(
                    rel(b_rho, approx) < 1e-7,
                    "rho={rho} z={z}: {b_rho} vs {approx}"
                );
            }
        }
    }

    /// Brute-force Biot-Savart field of an N-segment midpoint discretisation of the loop.
    fn brute_field(r: f64, i: f64, p: [f64; 3], n: usize) -> [f64; 3] {
        let mut b = [0.0; 3];
        let dphi = 2.0 * PI / n as f64;
        for s in 0..n {
            let phi = (s as f64 + 0.5) * dphi;
            let (sn, cs) = phi.sin_cos();
            let src = [r * cs, r * sn, 0.0];
            let dl = [-r * sn * dphi, r * cs * dphi, 0.0];
            let d = [p[0] - src[0], p[1] - src[1], p[2] - src[2]];
            let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let inv3 = 1.0 / (d2 * d2.sqrt());
            b[0] += (dl[1] * d[2] - dl[2] * d[1]) * inv3;
            b[1] += (dl[2] * d[0] - dl[0] * d[2]) * inv3;
            b[2] += (dl[0] * d[1] - dl[1] * d[0]) * inv3;
        }
        let c = MU0 * i / (4.0 * PI);
        [c * b[0], c * b[1], c * b[2]]
    }

    #[test]
    fn off_axis_field_matches_brute_force() {
        let (r, i) = (0.5, 7.0);
        for &(rho, z) in &[
            (0.2, 0.1),
            (0.45, 0.05),
            (0.8, -0.3),
            (2.0, 1.5),
            (0.01, 0.4),
        ] {
            let (b_rho, b_z) = loop_radial_field(r, i, rho, z);
            let b = brute_field(r, i, [rho, 0.0, z], 20_000);
            let scale = b_rho.hypot(b_z);
            assert!((b[0] - b_rho).abs() < 1e-9 * scale, "B_rho at ({rho},{z})");
            assert!(b[1].abs() < 1e-9 * scale, "B_phi at ({rho},{z})");
            assert!((b[2] - b_z).abs() < 1e-9 * scale, "B_z at ({rho},{z})");
        }
    }

    #[test]
    fn mutual_inductance_limits_and_symmetry() {
        // Far limit: μ0 π r1² r2² / (2 d³) (1 + O((r/d)²)).
        let (r1, r2) = (0.3, 0.2);
        for &d in &[1e3, 1e5] {
            let m = coaxial_mutual_inductance(r1, r2, d);
            let far = MU0 * PI * r1 * r1 * r2 * r2 / (2.0 * d * d * d);
            assert!(rel(m, far) < 1e-6, "d = {d}: {m} vs {far}");
        }
        // Symmetric in (r1, r2) and even in d.
        let a = coaxial_mutual_inductance(0.5, 0.3, 0.2);
        let b = coaxial_mutual_inductance(0.3, 0.5, -0.2);
        assert!(rel(a, b) < 1e-15);
        // Close loops: M → μ0 R (ln(8R/s) − 2) for separation s ≪ R.
        let (r, s) = (1.0, 1e-4);
        let m = coaxial_mutual_inductance(r, r, s);
        let close = MU0 * r * ((8.0 * r / s).ln() - 2.0);
        assert!(rel(m, close) < 1e-6, "{m} vs {close}");
    }

    #[test]
    fn mutual_inductance_matches_neumann_double_sum() {
        // Neumann: M = μ0/(4π) ∮∮ dl1·dl2 / |r1 − r2|, reduced by symmetry to one angle.
        let (r1, r2, d) = (0.5, 0.49, 0.3);
        let n = 20_000;
        let dphi = 2.0 * PI / n as f64;
        let mut sum = 0.0;
        for s in 0..n {
            let phi = (s as f64 + 0.5) * dphi;
            let dist = (r1 * r1 + r2 * r2 - 2.0 * r1 * r2 * phi.cos() + d * d).sqrt();
            sum += r1 * r2 * phi.cos() / dist * dphi;
        }
        let brute = MU0 / (4.0 * PI) * 2.0 * PI * sum;
        let m = coaxial_mutual_inductance(r1, r2, d);
        assert!(rel(m, brute) < 1e-10, "{m} vs {brute}");
    }

    #[test]
    fn force_is_derivative_of_mutual_inductance() {
        let (i1, i2) = (3.0, -5.0);
        for &(r1, r2, d) in &[
            (0.5, 0.49, 0.3),
            (1.0, 1.0, 0.01),
            (0.2, 0.7, -0.4),
            (0.3, 0.3, 2.0),
            (0.1, 0.2, 40.0),
        ] {
            let h: f64 = 1e-5 * f64::abs(d);
            let dm = (coaxial_mutual_inductance(r1, r2, d + h)
                - coaxial_mutual_inductance(r1, r2, d - h))
                / (2.0 * h);
            let f = coaxial_force(r1, r2, d, i1, i2);
            assert!(
                rel(f, i1 * i2 * dm) < 1e-7,
                "({r1},{r2},{d}): {f} vs {}",
                i1 * i2 * dm
            );
        }
    }

    #[test]
    fn force_sign_convention() {
        // Same-sense currents attract: F_z on loop 2 at z = d > 0 is negative.
        assert!(coaxial_force(0.5, 0.4, 0.2, 10.0, 10.0) < 0.0);
        // Opposite currents repel.
        assert!(coaxial_force(0.5, 0.4, 0.2, 10.0, -10.0) > 0.0);
        // Loop 2 below loop 1 is pulled up.
        assert!(coaxial_force(0.5, 0.4, -0.2, 10.0, 10.0) > 0.0);
        // Newton's third law: force on loop 1 from loop 2 is the opposite.
        let f21 = coaxial_force(0.5, 0.4, 0.2, 3.0, 7.0);
        let f12 = coaxial_force(0.4, 0.5, -0.2, 7.0, 3.0);
        assert!(rel(f12, -f21) < 1e-14);
    }

    #[test]
    fn force_closed_form_matches_stated_equation() {
        let (r1, r2, d, i1, i2) = (0.5, 0.49, 0.3, 2.0, 3.0);
        let p = (r1 + r2) * (r1 + r2) + d * d;
        let m = 4.0 * r1 * r2 / p;
        let (k, e) = ellip_k_e(m);
        let kk = m.sqrt();
        let stated = -MU0 * i1 * i2 * d * kk / (2.0 * (r1 * r2).sqrt())
            * (-k + (r1 * r1 + r2 * r2 + d * d) / ((r1 - r2) * (r1 - r2) + d * d) * e);
        assert!(rel(coaxial_force(r1, r2, d, i1, i2), stated) < 1e-12);
    }

    #[test]
    fn force_dipole_limit() {
        let (r1, r2, i1, i2) = (0.3, 0.2, 4.0, 6.0);
        let (m1, m2) = (i1 * PI * r1 * r1, i2 * PI * r2 * r2);
        for &d in &[1e2, 1e4] {
            let f = coaxial_force(r1, r2, d, i1, i2);
            let dip = -3.0 * MU0 * m1 * m2 / (2.0 * PI * d.powi(4));
            // Leading correction is O((r/d)²).
            assert!(
                rel(f, dip) < 50.0 * (r1 / d).powi(2),
                "d = {d}: {f} vs {dip}"
            );
        }
        // Cross-check with the dipole module.
        let d = 1e3;
        let f = crate::magnetics::dipole::dipole_force(
            crate::Vec3::new(0.0, 0.0, m1),
            crate::Vec3::new(0.0, 0.0, m2),
            crate::Vec3::new(0.0, 0.0, d),
        );
        assert!(rel(coaxial_force(r1, r2, d, i1, i2), f.z) < 1e-5);
    }

    #[test]
    fn force_matches_brute_force_double_integral() {
        // F on loop 2 = i2 Σ dl2 × B1, with B1 from a brute-force Biot-Savart sum over loop 1.
        let (r1, r2, d, i1, i2) = (0.5, 0.49, 0.3, 2.0, 3.0);
        let (n1, n2) = (2000, 2000);
        let mut f = [0.0; 3];
        let dphi = 2.0 * PI / n2 as f64;
        for s in 0..n2 {
            let phi = (s as f64 + 0.5) * dphi + 0.123; // offset: no node alignment
            let (sn, cs) = phi.sin_cos();
            let p = [r2 * cs, r2 * sn, d];
            let dl = [-r2 * sn * dphi, r2 * cs * dphi, 0.0];
            let b = brute_field(r1, i1, p, n1);
            f[0] += i2 * (dl[1] * b[2] - dl[2] * b[1]);
            f[1] += i2 * (dl[2] * b[0] - dl[0] * b[2]);
            f[2] += i2 * (dl[0] * b[1] - dl[1] * b[0]);
        }
        let fz = coaxial_force(r1, r2, d, i1, i2);
        assert!(rel(f[2], fz) < 1e-6, "{} vs {fz}", f[2]);
        assert!(f[0].abs() < 1e-9 * fz.abs() && f[1].abs() < 1e-9 * fz.abs());
    }

    #[test]
    fn hoop_tension_is_virtual_work_of_inductance() {
        let (a, i) = (1e-3, 250.0);
        for &r in &[0.1, 1.0, 7.5] {
            let h = 1e-6 * r;
            let dl = (ring_self_inductance(r + h, a) - ring_self_inductance(r - h, a)) / (2.0 * h);
            let t_fd = i * i / 2.0 * dl / (2.0 * PI);
            let t = ring_hoop_tension(r, a, i);
            assert!(rel(t, t_fd) < 1e-8, "R = {r}: {t} vs {t_fd}");
        }
        let (r, a) = (2.0, 0.01);
        let l = ring_self_inductance(r, a);
        assert!(rel(l, MU0 * r * ((8.0 * r / a).ln() - 2.0 + 0.25)) < 1e-15);
    }

    #[test]
    fn cutoff_reproduces_hoop_tension() {
        let (a, i) = (1e-4, 40.0);
        let r = 1e4 * a;
        let l = cutoff_length(a);
        assert!(rel(l, 0.5 * a * 0.75_f64.exp()) < 1e-15);
        let b = MU0 * i / (4.0 * PI * r) * (-(l / (4.0 * r)).tan().ln());
        let t_filament = b * i * r;
        let t = ring_hoop_tension(r, a, i);
        assert!(rel(t_filament, t) < 1e-6, "{t_filament} vs {t}");
    }

    #[test]
    fn cutoff_self_field_matches_brute_force_arc_sum() {
        // Midpoint sum of the Biot-Savart integrand over the ring excluding |s − s'| < l, on
        // the half ring θ ∈ [θ0, π] (doubled), with geometric spacing θ = θ0 e^u.
        let (r, i, a) = (1.0, 1.0, 1e-3);
        let l = cutoff_length(a);
        let theta0 = l / r;
        let n = 20_000;
        let du = (PI / theta0).ln() / n as f64;
        let mut sum = 0.0;
        for s in 0..n {
            let th = theta0 * ((s as f64 + 0.5) * du).exp();
            sum += 2.0 * th * du / (4.0 * r * (0.5 * th).sin());
        }
        let b_brute = MU0 * i / (4.0 * PI) * sum;
        let b_exact = MU0 * i / (4.0 * PI * r) * (-(l / (4.0 * r)).tan().ln());
        assert!(rel(b_brute, b_exact) < 1e-6, "{b_brute} vs {b_exact}");
    }
}
