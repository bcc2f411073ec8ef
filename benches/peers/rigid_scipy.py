#!/usr/bin/env python3
"""SciPy peer for the two rigid-coil deployment problems (seed §3.2.1 "separate", §3.2.2 "unfold").

A plain `scipy.integrate.solve_ivp(method="RK45")` model, the way the NIAC report's MATLAB ode45
models ran. It is the speed and correctness baseline for the Rust solver. SI units throughout.

Coils
-----
A circle of radius R = 0.5 m, 17 nodes p_k = c + R (cos φ_k e1 + sin φ_k e2), φ_k = 2πk/17, joined
into a closed polyline of 17 straight segments. The effective current is 100 A × 90 turns = 9000 A.

Biot-Savart (seed §3.1.1)
-------------------------
Field at p of a straight segment a → b carrying current I, with r_a = p − a, r_b = p − b (exact
finite-segment formula, in its stable form):

    B = μ0 I / (4π) · (r_a × r_b) (|r_a| + |r_b|) / (|r_a| |r_b| (|r_a| |r_b| + r_a·r_b))

The source field is the sum over the 17 source segments. The force on a target coil is
F = I_t ∮ dl × B. On each target segment a → b (e = b − a) it is evaluated by 2-point
Gauss-Legendre on [0, 1]: p_g = a + e t_g, weights w_g (sum 1), dF = I_t w_g e × B(p_g). The torque
about O is Σ (p_g − O) × dF. Each coil feels the field of the other one: one batched NumPy
evaluation gives both (2 coils × 17 segments × 2 points × 17 source segments).

Problem 1, separate (seed §3.2.1, Table 5)
------------------------------------------
Coaxial coils on the z axis, centres z1(0) = 0 and z2(0) = 5 m, at rest. Coil 2 carries the
opposite current (−9000 A), so the coils repel; `main` checks the sign. Translation along z only,
state (z1, z2, v1, v2), m = 10.2 kg each. Three tethers at α_j = 2πj/3 join the rim point
(R cos α_j, R sin α_j) of coil 1 to the same point of coil 2. Each has natural length L_t = 6 m,
stiffness k = 0.1 N/m and dashpot b = 2/3 kg/s along the tether, and both act only when it is
taut. With P = q2 − q1, ℓ = |P|, P̂ = P/ℓ, ℓ̇ = P̂·(v2 − v1):

    force on coil 2 from tether j = −[k (ℓ − L_t) + b ℓ̇] P̂ H(ℓ − L_t),  opposite on coil 1
    m z̈1 = F_z(1←2) + Σ_j T_j P̂_jz,   m z̈2 = F_z(2←1) − Σ_j T_j P̂_jz

Analytic equilibrium: 3 k (L − L_t) = F(L), with F(L) the repulsion at separation L, solved by
brentq.

Problem 2, unfold (seed §3.2.2)
-------------------------------
The hinge axis runs through the origin along u = (0, −1, 0). Panel i at angle θ_i has direction
e(θ) = (cos θ, 0, sin θ) (a rotation by θ about u takes x̂ to e). Its coil lies in the panel plane
with centre L_m e(θ), L_m = 10 m, and normal n(θ) = (−sin θ, 0, cos θ) = e × ŷ. The nodes are
p = L_m e + R (cos φ e + sin φ ŷ). The currents are +9000 A (coil 1) and −9000 A (coil 2), so the
moments are antiparallel at θ1 = θ2, the coils repel and the panels open. θ1(0) = −π/8,
θ2(0) = +π/8 (hinge angle 45°), at rest.

    I_h θ̈1 =  κ (θ2 − θ1 − θ0) − β θ̇1 + Q1
    I_h θ̈2 = −κ (θ2 − θ1 − θ0) − β θ̇2 + Q2,     Q_i = τ_i(about 0, from the other coil) · u

κ = 1 N m/rad, β = 60 N m s/rad, θ0 = π/4, I_h = m_c (R²/2 + L_m²) + m_panel h²/3 with
m_c = 0.1 kg, m_panel = 10 kg, h = 20 m (= 1343.35 kg m²). Equilibrium of the symmetric
configuration (θ1 = −Δ/2, θ2 = Δ/2): κ (Δ − θ0) = Q2(Δ), solved by brentq.

Usage
-----
    python3 benches/peers/rigid_scipy.py           # rtol 1e-6 and 1e-8 (atol 1e-9), best of 3
    python3 benches/peers/rigid_scipy.py --quick   # rtol 1e-6 only

Prints one JSON object on stdout: the self-checks, the brentq equilibria, and for each RK45 run
the final state, nfev, accepted steps and wall time (best of 3). Each problem also gets one
untimed DOP853 reference run (rtol 1e-12, atol 1e-14); the RK45 finals are compared with it.
The separate case is settled at 400 s (decay rate 3b/m ≈ 0.2 /s), so its RK45 residual against
the equilibrium is integration error, limited by atol on the velocities. The unfold case is not
quite settled at 600 s (decay rate β/(2 I_h) ≈ 0.022 /s from a 3.2° offset), so the true angle at
600 s still lies 5.6e-6° above the equilibrium. NumPy's ufuncs are single-threaded, so this
is a one-core number.
"""
import argparse
import json
import sys
import time

import numpy as np
from scipy.integrate import quad_vec, solve_ivp
from scipy.optimize import brentq

# ---------------------------------------------------------------------------------------------
# Constants (seed Table 5)
# ---------------------------------------------------------------------------------------------
MU0 = 4e-7 * np.pi
MU0_4PI = MU0 / (4.0 * np.pi)
R = 0.5                      # coil radius (m)
N_NODES = 17                 # nodes (= segments) per coil
I_EFF = 100.0 * 90.0         # effective current: 100 A × 90 turns (A)
PHI = 2.0 * np.pi * np.arange(N_NODES) / N_NODES

# 2-point Gauss-Legendre on [0, 1]
_X, _W = np.polynomial.legendre.leggauss(2)
GL_T = 0.5 * (1.0 + _X)      # 0.5 ∓ 0.5/√3
GL_W = 0.5 * _W              # 0.5, 0.5 (sum 1)

# Solver settings
ATOL = 1e-9
RTOLS = (1e-6, 1e-8)
REPEATS = 3                  # wall time = best of REPEATS
# tight reference run (one run, untimed) that the RK45 finals are compared against
REF_METHOD, REF_RTOL, REF_ATOL = "DOP853", 1e-12, 1e-14

# Problem 1, separate (seed §3.2.1)
SEP_MASS = 10.2              # kg per coil
SEP_LT = 6.0                 # tether natural length (m)
SEP_K = 0.1                  # tether stiffness (N/m), each
SEP_B = 2.0 / 3.0            # tether dashpot (kg/s), each
SEP_ALPHA = 2.0 * np.pi * np.arange(3) / 3.0
SEP_RIM = np.stack([R * np.cos(SEP_ALPHA), R * np.sin(SEP_ALPHA), np.zeros(3)])  # (3, 3)
SEP_Z0 = (0.0, 5.0)          # initial centres (m)
SEP_T_END = 400.0            # s

# Problem 2, unfold (seed §3.2.2)
UNF_U = np.array([0.0, -1.0, 0.0])   # hinge axis through the origin
UNF_LM = 10.0                # coil centre distance from the hinge (m)
UNF_KAPPA = 1.0              # hinge spring (N m/rad)
UNF_BETA = 60.0              # hinge damper (N m s/rad)
UNF_THETA0 = np.pi / 4.0     # hinge spring rest angle (rad)
UNF_MC, UNF_MP, UNF_H = 0.1, 10.0, 20.0
UNF_IH = UNF_MC * (R**2 / 2.0 + UNF_LM**2) + UNF_MP * UNF_H**2 / 3.0   # 1343.35 kg m²
UNF_TH0 = (-np.pi / 8.0, np.pi / 8.0)
UNF_T_END = 600.0            # s

EX = np.array([1.0, 0.0, 0.0])
EY = np.array([0.0, 1.0, 0.0])
EZ = np.array([0.0, 0.0, 1.0])


# ---------------------------------------------------------------------------------------------
# Geometry and Biot-Savart. Point arrays are component-first, shape (3, ...): the x, y, z planes
# are contiguous, which makes the small element-wise NumPy expressions about 2x faster than an
# (..., 3) layout with np.cross / einsum.
# ---------------------------------------------------------------------------------------------
def cross(u, v):
    """Cross product of component-first arrays (3, ...)."""
    return np.stack([u[1] * v[2] - u[2] * v[1],
                     u[2] * v[0] - u[0] * v[2],
                     u[0] * v[1] - u[1] * v[0]])


def coil_nodes(centre, e1, e2):
    """The 17 nodes c + R (cos φ_k e1 + sin φ_k e2), shape (3, 17)."""
    return (np.asarray(centre, float)[:, None]
            + R * (np.asarray(e1, float)[:, None] * np.cos(PHI)
                   + np.asarray(e2, float)[:, None] * np.sin(PHI)))


def segment_field(p, a, b):
    """Field per ampere (T/A) at points p (3, ..., P) of the segments a → b (3, ..., S), summed
    over the segments: (3, ..., P). Exact straight-segment formula in the stable form
    μ0/(4π) (r_a × r_b)(|r_a| + |r_b|) / (|r_a||r_b| (|r_a||r_b| + r_a·r_b)),
    with r_a = p − a, r_b = p − b."""
    ra = p[..., :, None] - a[..., None, :]                # (3, ..., P, S)
    rb = p[..., :, None] - b[..., None, :]
    na = np.sqrt(ra[0] * ra[0] + ra[1] * ra[1] + ra[2] * ra[2])
    nb = np.sqrt(rb[0] * rb[0] + rb[1] * rb[1] + rb[2] * rb[2])
    nab = na * nb
    dot = ra[0] * rb[0] + ra[1] * rb[1] + ra[2] * rb[2]
    coef = MU0_4PI * (na + nb) / (nab * (nab + dot))      # (..., P, S)
    return (cross(ra, rb) * coef).sum(axis=-1)


def mutual(nodes1, i1, nodes2, i2, origin=np.zeros(3)):
    """Force (N) and torque about `origin` (N m) on each coil from the other one.

    nodes1, nodes2: (3, 17). Returns (F, tau), each shape (2, 3): row 0 is on coil 1 (from 2),
    row 1 on coil 2 (from 1).
    """
    a = np.stack([nodes1, nodes2], axis=1)                # (3, 2, 17): [component, coil, node]
    b = np.roll(a, -1, axis=2)
    e = b - a
    # target Gauss points p = a + e t_g, flattened to (3, 2, 34) (node-major, point-minor)
    p = (a[..., None] + e[..., None] * GL_T).reshape(3, 2, -1)
    eg = np.repeat(e, len(GL_T), axis=2)                  # segment vector at each point
    wg = np.tile(GL_W, N_NODES)                           # weight at each point
    cur = np.array([i1, i2])
    # the source of coil 1 is coil 2 and vice versa
    bfield = segment_field(p, a[:, ::-1], b[:, ::-1]) * cur[::-1, None]
    dF = cross(eg, bfield) * (cur[:, None] * wg)          # (3, 2, 34)
    torque = cross(p - np.asarray(origin, float)[:, None, None], dF)
    return dF.sum(axis=2).T, torque.sum(axis=2).T


# ---------------------------------------------------------------------------------------------
# Problem 1: separate (seed §3.2.1)
# ---------------------------------------------------------------------------------------------
def sep_coils(z1, z2):
    return coil_nodes((0.0, 0.0, z1), EX, EY), coil_nodes((0.0, 0.0, z2), EX, EY)


def sep_currents():
    """(I1, I2): coil 2 gets the opposite sense so they repel. The sign is checked, and flipped
    if the Biot-Savart force does not push coil 2 away from coil 1."""
    i1, i2 = I_EFF, -I_EFF
    n1, n2 = sep_coils(*SEP_Z0)
    if mutual(n1, i1, n2, i2)[0][1, 2] <= 0.0:
        i2 = -i2
    return i1, i2


SEP_I1, SEP_I2 = sep_currents()


def sep_rhs(_t, y):
    """y = (z1, z2, v1, v2)."""
    z1, z2, v1, v2 = y
    n1, n2 = sep_coils(z1, z2)
    force = mutual(n1, SEP_I1, n2, SEP_I2)[0]
    # tethers (seed §3.2.1): rim point q1_j of coil 1 → the same rim point q2_j of coil 2
    q1 = np.array([0.0, 0.0, z1])[:, None] + SEP_RIM      # (3, 3): [component, tether]
    q2 = np.array([0.0, 0.0, z2])[:, None] + SEP_RIM
    P = q2 - q1
    ell = np.sqrt((P * P).sum(axis=0))                    # (3,) tether lengths
    phat = P / ell
    ell_dot = phat[2] * (v2 - v1)                         # P̂ · (v2 − v1), velocities along z
    tension = (SEP_K * (ell - SEP_LT) + SEP_B * ell_dot) * (ell > SEP_LT)   # H(ℓ − L_t)
    tz = tension @ phat[2]                                # Σ_j T_j P̂_jz
    return [v1, v2, (force[0, 2] + tz) / SEP_MASS, (force[1, 2] - tz) / SEP_MASS]


def sep_repulsion(sep):
    """z-force (N) on coil 2 from coil 1 with coil 1 at 0 and coil 2 at `sep`."""
    n1, n2 = sep_coils(0.0, sep)
    return mutual(n1, SEP_I1, n2, SEP_I2)[0][1, 2]


def sep_equilibrium():
    """Separation L with 3 k (L − L_t) = F(L)."""
    g = lambda L: 3.0 * SEP_K * (L - SEP_LT) - sep_repulsion(L)
    hi = SEP_LT + 1.0
    while g(hi) <= 0.0:
        hi += 1.0
    return brentq(g, SEP_LT, hi, xtol=1e-14, rtol=4 * np.finfo(float).eps)


def sep_solve(rtol, atol=ATOL, method="RK45"):
    y0 = [SEP_Z0[0], SEP_Z0[1], 0.0, 0.0]
    return solve_ivp(sep_rhs, (0.0, SEP_T_END), y0, method=method, rtol=rtol, atol=atol)


# ---------------------------------------------------------------------------------------------
# Problem 2: unfold (seed §3.2.2)
# ---------------------------------------------------------------------------------------------
UNF_I1, UNF_I2 = I_EFF, -I_EFF


def panel_coil(theta):
    e = np.array([np.cos(theta), 0.0, np.sin(theta)])
    return coil_nodes(UNF_LM * e, e, EY)


def unf_q(th1, th2):
    """Generalised hinge forces (Q1, Q2) = torque about the origin · u (N m)."""
    tau = mutual(panel_coil(th1), UNF_I1, panel_coil(th2), UNF_I2)[1]
    return tau @ UNF_U


def unf_rhs(_t, y):
    """y = (θ1, θ2, θ̇1, θ̇2)."""
    th1, th2, w1, w2 = y
    q1, q2 = unf_q(th1, th2)
    spring = UNF_KAPPA * (th2 - th1 - UNF_THETA0)
    return [w1, w2,
            (spring - UNF_BETA * w1 + q1) / UNF_IH,
            (-spring - UNF_BETA * w2 + q2) / UNF_IH]


def unf_equilibrium():
    """Hinge angle Δ of the symmetric configuration with κ (Δ − θ0) = Q2(Δ)."""
    g = lambda d: UNF_KAPPA * (d - UNF_THETA0) - unf_q(-d / 2.0, d / 2.0)[1]
    hi = UNF_THETA0 + 0.1
    while g(hi) <= 0.0:
        hi += 0.1
    return brentq(g, UNF_THETA0, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps)


def unf_solve(rtol, atol=ATOL, method="RK45"):
    y0 = [UNF_TH0[0], UNF_TH0[1], 0.0, 0.0]
    return solve_ivp(unf_rhs, (0.0, UNF_T_END), y0, method=method, rtol=rtol, atol=atol)


# ---------------------------------------------------------------------------------------------
# Checks
# ---------------------------------------------------------------------------------------------
def self_check():
    """The segment formula against adaptive quadrature of the Biot-Savart integral, Newton's third
    law, the force and torque signs, and the dipole far field."""
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(8):
        a, b = rng.normal(size=3), rng.normal(size=3)
        p = rng.normal(size=3) * 2.0
        d = b - a

        def integrand(t):
            r = p - (a + d * t)
            return MU0_4PI * np.cross(d, r) / np.linalg.norm(r) ** 3

        ref = quad_vec(integrand, 0.0, 1.0, epsabs=0.0, epsrel=1e-13)[0]
        got = segment_field(p[:, None], a[:, None], b[:, None])[:, 0]
        worst = max(worst, np.linalg.norm(got - ref) / np.linalg.norm(ref))

    # separate: repulsion, Newton 3, far field vs on-axis dipoles 3 μ0 m1 m2 / (2π z⁴)
    n1, n2 = sep_coils(*SEP_Z0)
    F = mutual(n1, SEP_I1, n2, SEP_I2)[0]
    area = 0.5 * N_NODES * R**2 * np.sin(2.0 * np.pi / N_NODES)   # polygon area
    zfar = 50.0
    dip = 3.0 * MU0 * (I_EFF * area) ** 2 / (2.0 * np.pi * zfar**4)
    # unfold: the magnetic torque opens the hinge at the start, Newton 3 on the torque
    q1, q2 = unf_q(*UNF_TH0)
    F_u, tau_u = mutual(panel_coil(UNF_TH0[0]), UNF_I1, panel_coil(UNF_TH0[1]), UNF_I2)
    return {
        "segment_formula_max_rel_err_vs_quad": worst,
        "separate_current_2_A": SEP_I2,
        "separate_force_on_2_at_start_N": F[1, 2],
        "separate_repels": bool(F[1, 2] > 0.0),
        "separate_newton3_rel": float(np.linalg.norm(F[0] + F[1]) / np.linalg.norm(F[1])),
        "separate_far_field_bs_over_dipole_at_50m": sep_repulsion(zfar) / dip,
        "unfold_Q_at_start_Nm": [q1, q2],
        "unfold_torque_opens": bool(q2 - q1 > 0.0),
        "unfold_newton3_force_rel": float(np.linalg.norm(F_u[0] + F_u[1]) / np.linalg.norm(F_u[1])),
        "unfold_newton3_torque_rel": float(np.linalg.norm(tau_u[0] + tau_u[1])
                                           / np.linalg.norm(tau_u[1])),
    }


# ---------------------------------------------------------------------------------------------
# Driver
# ---------------------------------------------------------------------------------------------
def timed(solve, rtol):
    """Run `solve(rtol)` REPEATS times; return the last solution and the best wall time (s)."""
    best, sol = np.inf, None
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        sol = solve(rtol)
        best = min(best, time.perf_counter() - t0)
    if not sol.success:
        raise RuntimeError(sol.message)
    return sol, best


def rhs_cost(rhs, y, n=1000):
    """Mean wall time of one RHS evaluation (µs)."""
    t0 = time.perf_counter()
    for _ in range(n):
        rhs(0.0, y)
    return (time.perf_counter() - t0) / n * 1e6


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="skip the rtol 1e-8 runs")
    args = ap.parse_args()
    rtols = RTOLS[:1] if args.quick else RTOLS

    checks = self_check()
    if not checks["separate_repels"]:
        sys.exit("separate: the coils do not repel")
    if not checks["unfold_torque_opens"]:
        sys.exit("unfold: the magnetic torque does not open the hinge")

    L_eq = sep_equilibrium()
    ref = sep_solve(REF_RTOL, REF_ATOL, REF_METHOD)
    L_ref = ref.y[1, -1] - ref.y[0, -1]
    sep = {
        "t_end_s": SEP_T_END,
        "current_A": [SEP_I1, SEP_I2],
        "equilibrium_separation_m": L_eq,
        "repulsion_at_equilibrium_N": sep_repulsion(L_eq),
        "rhs_us": rhs_cost(sep_rhs, [0.0, L_eq, 0.0, 0.0]),
        "reference": {"method": REF_METHOD, "rtol": REF_RTOL, "atol": REF_ATOL,
                      "nfev": int(ref.nfev), "final_separation_m": L_ref,
                      "final_minus_equilibrium_m": L_ref - L_eq},
        "runs": [],
    }
    for rtol in rtols:
        sol, wall = timed(sep_solve, rtol)
        z1, z2, v1, v2 = sol.y[:, -1]
        sep["runs"].append({
            "rtol": rtol, "atol": ATOL,
            "final_separation_m": z2 - z1,
            "final_minus_equilibrium_m": z2 - z1 - L_eq,
            "final_minus_reference_m": z2 - z1 - L_ref,
            "final_z_m": [z1, z2],
            "final_v_m_s": [v1, v2],
            "nfev": int(sol.nfev),
            "steps": len(sol.t) - 1,
            "wall_s": wall,
        })

    D_eq = unf_equilibrium()
    ref = unf_solve(REF_RTOL, REF_ATOL, REF_METHOD)
    D_ref = ref.y[1, -1] - ref.y[0, -1]
    unf = {
        "t_end_s": UNF_T_END,
        "current_A": [UNF_I1, UNF_I2],
        "I_h_kg_m2": UNF_IH,
        "equilibrium_angle_deg": np.degrees(D_eq),
        "Q2_at_equilibrium_Nm": unf_q(-D_eq / 2.0, D_eq / 2.0)[1],
        "rhs_us": rhs_cost(unf_rhs, [-D_eq / 2.0, D_eq / 2.0, 0.0, 0.0]),
        "reference": {"method": REF_METHOD, "rtol": REF_RTOL, "atol": REF_ATOL,
                      "nfev": int(ref.nfev), "final_angle_deg": np.degrees(D_ref),
                      "final_minus_equilibrium_deg": np.degrees(D_ref - D_eq)},
        "runs": [],
    }
    for rtol in rtols:
        sol, wall = timed(unf_solve, rtol)
        th1, th2, w1, w2 = sol.y[:, -1]
        unf["runs"].append({
            "rtol": rtol, "atol": ATOL,
            "final_angle_deg": np.degrees(th2 - th1),
            "final_minus_equilibrium_deg": np.degrees(th2 - th1 - D_eq),
            "final_minus_reference_deg": np.degrees(th2 - th1 - D_ref),
            "final_theta_deg": [np.degrees(th1), np.degrees(th2)],
            "final_omega_rad_s": [w1, w2],
            "nfev": int(sol.nfev),
            "steps": len(sol.t) - 1,
            "wall_s": wall,
        })

    out = {
        "peer": "scipy solve_ivp RK45",
        "numpy": np.__version__,
        "scipy": __import__("scipy").__version__,
        "repeats": REPEATS,
        "self_check": checks,
        "separate": sep,
        "unfold": unf,
    }
    json.dump(out, sys.stdout, indent=2, default=float)
    print()


if __name__ == "__main__":
    main()
