"""Tests of the Python module: physics against closed forms, a preset run against the CLI,
arrays' shapes and dtypes, errors, interruption."""

import json
import math
import signal
import subprocess
import time

import numpy as np
import pytest

import hoop

MU0 = 4e-7 * math.pi


def ring(n, r=0.5, z=0.0):
    th = 2 * np.pi * np.arange(n) / n
    return np.stack([r * np.cos(th), r * np.sin(th), np.full(n, z)], axis=1)


# ---------------------------------------------------------------------------------------------
# magnetics against closed forms


def test_ring_hoop_tension():
    # the ring check: sum |F| / 2pi = mu0 I^2 / 4pi (ln(8R/a) - 3/4) within 0.2%
    n, r, a, i = 1024, 0.5, 2e-3, 9000.0
    f = hoop.self_force(ring(n, r), i, a)
    assert f.shape == (n, 3) and f.dtype == np.float64
    tension = np.linalg.norm(f, axis=1).sum() / (2 * np.pi)
    exact = MU0 * i**2 / (4 * np.pi) * (math.log(8 * r / a) - 0.75)
    assert abs(tension / exact - 1) < 2e-3
    # outward, radial, and no net force on a closed ring
    radial = np.einsum("ij,ij->i", f, ring(n, r) / r)
    assert np.all(radial > 0)
    assert np.linalg.norm(f.sum(axis=0)) < 1e-6 * np.abs(f).sum()


def test_self_force_scales_with_current_squared_and_accepts_lists():
    x = ring(64)
    f1 = hoop.self_force(x, 100.0, 2e-3)
    f2 = hoop.self_force(x.tolist(), 200, 2e-3)  # a list of lists, an int current
    np.testing.assert_allclose(f2, 4 * f1, rtol=1e-12)
    f3 = hoop.self_force(x, 100.0, 2e-3, order=3, exclusion="neighbours:1")
    assert f3.shape == (64, 3)


def test_field_at_ring_centre():
    # B = mu0 I / 2R on the axis at the centre of a ring (a polygon of 4096 sides: 1e-6)
    r, i = 0.5, 1000.0
    b = hoop.field(ring(4096, r), i, np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.3]]))
    assert b.shape == (2, 3) and b.dtype == np.float64
    assert abs(b[0, 2] / (MU0 * i / (2 * r)) - 1) < 1e-5
    # on the axis at height z: mu0 I R^2 / 2 (R^2 + z^2)^1.5
    z = 0.3
    assert abs(b[1, 2] / (MU0 * i * r**2 / (2 * (r**2 + z**2) ** 1.5)) - 1) < 1e-5
    assert abs(b[0, 0]) < 1e-12 and abs(b[0, 1]) < 1e-12


def test_mutual_force_of_far_coaxial_rings_is_the_dipole_force():
    # two coaxial rings far apart: F = 3 mu0 m1 m2 / (2 pi d^4), opposite currents repel; the
    # next order is O((r/d)^2) = 2.5e-5 here, the polygons' area deficit (2 pi/N)^2/3 = 1.3e-5
    r, d, i = 0.05, 10.0, 100.0
    a, b = ring(1024, r, 0.0), ring(1024, r, d)
    force, torque = hoop.mutual_force(a, i, b, -i)
    assert force.shape == (3,) and torque.shape == (3,)
    m = i * math.pi * r**2
    dip = 3 * MU0 * m * m / (2 * math.pi * d**4)
    assert force[2] < 0  # A is pushed away from B (B is above)
    assert abs(-force[2] / dip - 1) < 1e-3
    assert np.linalg.norm(torque) < 1e-6 * abs(force[2]) * r


def test_inductance_of_a_ring():
    # L = mu0 R (ln(8R/a) - 7/4); Neumann's M of far coaxial rings -> mu0 pi R^4 / 2 d^3
    r, a = 0.5, 2e-3
    l = hoop.inductance(ring(1024, r), a)
    exact = MU0 * r * (math.log(8 * r / a) - 1.75)
    assert abs(l / exact - 1) < 2e-3
    m = hoop.mutual_inductance(ring(1024, 0.05), ring(1024, 0.05, 10.0))
    assert abs(m / (MU0 * math.pi * 0.05**4 / (2 * 10.0**3)) - 1) < 1e-3


# ---------------------------------------------------------------------------------------------
# scenarios and runs


def test_preset_run_equals_the_cli(tmp_path, hoop_cli):
    res = hoop.run(hoop.preset("separate-baseline", {"coil.nodes": 64}))
    out = tmp_path / "cli"
    subprocess.run(
        [hoop_cli, "run", "--preset", "separate-baseline", "--set", "coil.nodes=64", "--out", str(out)],
        check=True,
        capture_output=True,
    )
    cli = json.loads((out / "summary.json").read_text())
    sep, ref = res.summary["final"]["separation_m"], cli["final"]["separation_m"]
    assert abs(sep - ref) <= 1e-12 * abs(ref)
    assert res.status == cli["status"] == "finished"
    for k in ("steps", "steady", "deployment_time_s", "t_end_s"):
        assert res.summary[k] == cli[k]
    # the in-memory timeseries and frames are the files' (the same steps; timeseries.csv holds
    # 10 significant digits)
    cols = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert list(res.timeseries) == cols
    table = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1, ndmin=2)
    for k, c in enumerate(cols):
        np.testing.assert_allclose(res.timeseries[c], table[:, k], rtol=1e-9, atol=1e-300)
    np.testing.assert_array_equal(res.positions, np.load(out / "positions.npy"))


def test_run_arrays_and_folder(tmp_path):
    scen = hoop.preset("separate-baseline")
    res = hoop.run(scen, out=tmp_path / "run")
    assert res.status == "finished" and res.message is None
    assert res.out == str(tmp_path / "run")
    p = res.positions
    assert p.dtype == np.float64 and p.ndim == 3 and p.shape[1:] == (34, 3)  # 2 coils of 17 nodes
    ts = res.timeseries
    assert all(v.dtype == np.float64 and v.shape == (p.shape[0],) for v in ts.values())
    # the separation column is the distance of the two coils' centroids in the frames
    c0, c1 = p[:, :17].mean(axis=1), p[:, 17:].mean(axis=1)
    np.testing.assert_allclose(ts["separation_m"], np.linalg.norm(c1 - c0, axis=1), rtol=1e-9)
    for f in ("summary.json", "timeseries.csv", "positions.npy", "scenario.toml"):
        assert (tmp_path / "run" / f).exists()
    # the same scenario again into its own folder replaces it; another one is refused
    hoop.run(scen, out=tmp_path / "run")
    other = scen.copy()
    other.set("tethers.stiffness", 0.5)
    with pytest.raises(ValueError, match="another scenario"):
        hoop.run(other, out=tmp_path / "run")
    assert hoop.run(other, out=tmp_path / "run", force=True).status == "finished"


def test_scenario_set_to_toml_and_params():
    s = hoop.preset("separate-baseline", {"coil.nodes": 33, "tethers.stiffness": 0.25})
    assert s.mode == "separate" and s.source == "<preset separate-baseline>"
    d = s.to_dict()
    assert [c["nodes"] for c in d["coil"]] == [33, 33]
    assert d["tethers"]["stiffness"] == 0.25
    s.set("coil[1].current", -50.0)
    s.set("solver.t_end=300")  # the CLI's KEY=VALUE text
    s2 = hoop.Scenario.from_toml(s.to_toml())
    assert s2.to_dict() == s.to_dict()
    assert s2.to_dict()["coil"][1]["current"] == -50.0
    g = hoop.params(s)
    assert isinstance(g, dict) and "gamma" in g and all(isinstance(v, float) for v in g.values())
    # k* scales with the stiffness
    g2 = hoop.params(hoop.preset("separate-baseline", {"tethers.stiffness": 0.5}))
    assert abs(g2["k*"] / hoop.params(hoop.preset("separate-baseline", {"tethers.stiffness": 0.25}))["k*"] - 2) < 1e-12


def test_scenario_from_file(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(hoop.preset("separate-baseline").to_toml())
    for arg in (p, str(p)):
        s = hoop.Scenario.from_toml(arg)
        assert s.source == str(p) and s.mode == "separate"


def test_force_report():
    rep = hoop.force_report(hoop.preset("separate-baseline"))
    c0, c1 = rep["coils"]
    assert c0["nodes"] == 17 and len(c0["node_force"]) == 17
    # opposite currents repel: equal and opposite forces along the axis
    assert c0["force"][2] < 0 < c1["force"][2]
    assert abs(c0["force"][2] + c1["force"][2]) < 1e-9 * abs(c0["force"][2])
    assert c0["mean_tension_n"] > 0


def test_modes_match_the_ring_closed_form_and_the_cli(tmp_path, hoop_cli):
    toml = '[[coil]]\nshape = "circle"\nnodes = 64\ncurrent = 0.0\n'
    rep = hoop.modes(toml, count=4, current_fraction=0.0)
    assert rep["nodes"] == 64 and rep["dofs"] == 2 * 64 - 6
    assert rep["x"].shape == (64, 3) and rep["shapes"].shape == (4, 64, 3)
    # the classical in-plane ring mode n = 2, w^2 = (36/5) EI / (rho R^4), to the O((n/N)^2)
    # discretisation; defaults EI = 90 * 5e-5 N m^2, rho = 90 * 4e-7 * 8940 kg/m
    p = np.linalg.norm(np.roll(rep["x"], -1, axis=0) - rep["x"], axis=1).sum()
    r, ei, rho = p / (2 * math.pi), 90 * 5e-5, 90 * 4e-7 * 8940
    m0 = next(m for m in rep["modes"] if m["kind"] == "in_plane" and m["wavenumber"] == 2)
    want = 36 / 5 * ei / (rho * r**4)
    assert abs(math.sqrt(m0["eigenvalue_rad2_s2"] / want) - 1) < 0.01
    # mass-normalised: sum m |u|^2 = 1 with equal node masses rho p / N
    u = rep["shapes"][0]
    assert abs((u**2).sum() * rho * p / 64 - 1) < 1e-9
    # the CLI gives the same frequencies
    sc = tmp_path / "ring.toml"
    sc.write_text(toml)
    out = subprocess.run(
        [hoop_cli, "modes", str(sc), "--json", "--count", "4", "--currents", "0"],
        check=True, capture_output=True, text=True,
    ).stdout
    cli = json.loads(out)[0]["report"]["modes"]
    for a, b in zip(cli, rep["modes"]):
        assert a["frequency_hz"] == b["frequency_hz"]
    with pytest.raises(ValueError, match="current_fraction"):
        hoop.modes(toml, current_fraction=-1.0)
    with pytest.raises(ValueError, match="count"):
        hoop.modes(toml, count=0)


def test_sweep(tmp_path):
    sw = tmp_path / "sw.toml"
    sw.write_text(
        'base = "separate-baseline"\nset = ["solver.t_end=50"]\n'
        '[[axis]]\nkey = "tethers.stiffness"\nvalues = [0.2, 0.4, 0.8]\n'
    )
    t = hoop.sweep(sw, tmp_path / "out", jobs=2, frame=False)
    assert isinstance(t, dict)
    assert t["run"].dtype == np.int64 and list(t["run"]) == [0, 1, 2]
    np.testing.assert_array_equal(t["tethers.stiffness_n_m"], [0.2, 0.4, 0.8])
    assert list(t["status"]) == ["finished"] * 3
    assert t["steady"].dtype == np.bool_
    sep = t["separation_m"]
    assert sep.dtype == np.float64 and np.all(np.isfinite(sep))
    assert np.isnan(t["hinge_angle_deg"]).all()  # empty cells
    # a stiffer tether holds the coils closer
    assert sep[0] > sep[1] > sep[2]


def test_sweep_dataframe(tmp_path):
    pd = pytest.importorskip("pandas")
    sw = tmp_path / "sw.toml"
    sw.write_text('base = "separate-baseline"\nset = ["solver.t_end=20"]\n[[axis]]\nkey = "gamma"\nvalues = [1.0, 2.0]\n')
    df = hoop.sweep(sw, tmp_path / "out", jobs=1)
    assert isinstance(df, pd.DataFrame) and len(df) == 2 and list(df["run"]) == [0, 1]
    again = hoop.sweep(sw, tmp_path / "out")  # a rerun: every run skipped, the same table
    assert again.equals(df)


# ---------------------------------------------------------------------------------------------
# errors


def test_errors():
    x = ring(64)
    with pytest.raises(ValueError, match="at least 3 nodes, found 2"):
        hoop.self_force(x[:2], 100.0, 2e-3)
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        hoop.self_force(x[:, :2], 100.0, 2e-3)
    with pytest.raises(ValueError, match="non-finite"):
        y = x.copy()
        y[3, 1] = np.nan
        hoop.self_force(y, 100.0, 2e-3)
    with pytest.raises(ValueError, match="coincide"):
        hoop.self_force(np.vstack([x, x[-1:]]), 100.0, 2e-3)
    with pytest.raises(ValueError, match="wire_radius"):
        hoop.self_force(x, 100.0, -1.0)
    with pytest.raises(ValueError, match="exclusion"):
        hoop.self_force(x, 100.0, 2e-3, exclusion="none")
    with pytest.raises(ValueError, match="order"):
        hoop.self_force(x, 100.0, 2e-3, order=0)
    with pytest.raises(ValueError, match="unknown preset `nope`"):
        hoop.preset("nope")
    s = hoop.preset("separate-baseline")
    with pytest.raises(ValueError, match="nodes"):
        s.set("coil.nodes", "many")
    assert s.to_dict()["coil"][0]["nodes"] == 17  # unchanged after a refused set
    s2 = s.copy()
    s2.set("coil.nodes", 2)  # parses; the coil is refused when it is built
    with pytest.raises(ValueError, match="at least 3 nodes"):
        hoop.run(s2)
    with pytest.raises(ValueError, match="at least 3 nodes"):
        hoop.force_report(s2)
    with pytest.raises(ValueError, match="no_such_key"):
        s.set("no_such_key", 1)
    with pytest.raises(TypeError):
        s.set("coil.nodes", object())
    with pytest.raises(ValueError):
        hoop.Scenario.from_toml("mode = [")
    with pytest.raises(FileNotFoundError):
        hoop.Scenario.from_toml("/nonexistent/scenario.toml")
    with pytest.raises(OSError):
        hoop.sweep("/nonexistent/sweep.toml", "/tmp/hoop-nonexistent-out")
    with pytest.raises(ValueError, match="groups"):
        hoop.params(hoop.Scenario.from_toml('mode = "expand"\n[[coil]]\nshape = "circle"\n'))


def test_cli_message_for_bad_scenario(tmp_path, hoop_cli):
    # the exception's message is the CLI's one line (without its `error: ` prefix)
    p = tmp_path / "bad.toml"
    p.write_text('mode = "separate"\n[[coil]]\nnodes = 2\n[[coil]]\nnodes = 17\n')
    with pytest.raises(ValueError) as e:
        hoop.run(hoop.Scenario.from_toml(p))
    cli = subprocess.run([hoop_cli, "run", str(p), "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert cli.returncode == 2
    assert cli.stderr.strip() == f"error: {e.value}"


# ---------------------------------------------------------------------------------------------
# progress and interruption


def test_progress_callback():
    seen = []
    res = hoop.run(hoop.preset("separate-baseline", {"coil.nodes": 64}), progress=lambda t, te: seen.append((t, te)))
    assert res.status == "finished"
    assert seen and all(0 <= t <= te for t, te in seen)
    assert [t for t, _ in seen] == sorted(t for t, _ in seen)


@pytest.fixture
def sigint_raises():
    # Python's own SIGINT handler, whatever the process inherited: a shell without job control
    # starts a background command with SIGINT ignored, and Python then installs no handler, so
    # the Ctrl-C below would go unseen (DID NOT RAISE, twice, in CI runs started with `&`)
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def test_ctrl_c_keeps_the_frames(tmp_path, sigint_raises):
    # a SIGINT while the run steps (sent from the progress callback, as a user's Ctrl-C):
    # KeyboardInterrupt with the partial result, the frames kept in the folder
    sent = []

    def ctrl_c(t, t_end):
        if not sent:
            sent.append(t)
            signal.raise_signal(signal.SIGINT)

    # 512 nodes a coil, a run of about a second: the signal lands before it ends on a fast,
    # idle machine too (64 nodes finished in about 10 ms, before the first signal check)
    scen = hoop.preset("separate-baseline", {"coil.nodes": 512})
    with pytest.raises(KeyboardInterrupt) as e:
        hoop.run(scen, out=tmp_path / "run", progress=ctrl_c)
    res = e.value.result
    assert res.status == "interrupted"
    assert res.positions.shape[0] >= 1 and res.positions.shape[1:] == (1024, 3)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "interrupted"
    assert summary["t_end_s"] < 177.0  # stopped before the steady state the full run reaches
    np.testing.assert_array_equal(np.load(tmp_path / "run" / "positions.npy"), res.positions)
    # continued from the checkpoint, as hoop run --resume: the run reaches its steady state
    done = hoop.resume(tmp_path / "run")
    assert done.status == "finished" and done.summary["steady"]
    assert done.positions.shape[0] > res.positions.shape[0]
    whole = hoop.run(scen)  # the same run, never interrupted
    assert abs(done.summary["final"]["separation_m"] / whole.summary["final"]["separation_m"] - 1) < 1e-6
    # in memory too
    sent.clear()
    with pytest.raises(KeyboardInterrupt) as e:
        hoop.run(scen, progress=ctrl_c)
    assert e.value.result.status == "interrupted" and e.value.result.positions.shape[0] >= 1


def test_callback_exception_stops_the_run():
    def bad(t, t_end):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here") as e:
        hoop.run(hoop.preset("separate-baseline", {"coil.nodes": 64}), progress=bad)
    assert e.value.result.status == "interrupted"


def test_run_releases_the_gil():
    # a run in a thread; this thread keeps running Python meanwhile (with the GIL held by
    # the run it would wake once, when the run ends)
    import threading

    out = {}

    def work():
        out["res"] = hoop.run(hoop.preset("separate-baseline", {"coil.nodes": 64}))

    th = threading.Thread(target=work)
    th.start()
    ticks = 0
    while th.is_alive():
        ticks += 1
        time.sleep(0.002)
    th.join()
    assert out["res"].status == "finished"
    assert ticks >= 20
