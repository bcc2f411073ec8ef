"""Sweeps on any executor (issue 19): hoop.sweep_plan -> hoop.run_spec on a Dask
LocalCluster (or any pool) -> hoop.sweep_collect gives the CLI's results.csv and grids byte
for byte."""
import concurrent.futures
import os
import pickle
import subprocess
import sys
import time

import pytest

import hoop

# 12 Separate runs, 3 x 4
SWEEP = """base = "separate-baseline"
set = ["solver.t_end=200"]
[[axis]]
key = "b*"
values = [0.05, 0.1, 0.2]
[[axis]]
key = "tethers.stiffness"
linspace = [0.05, 0.2, 4]
"""
GRIDS = ["deployment_time_s.npy", "separation_m.npy", "hinge_angle_deg.npy"]


def distributed():
    """dask.distributed, or a skip saying why (a failure under HOOP_REQUIRE_DASK=1, as in CI)."""
    try:
        import dask.distributed
    except ImportError as e:
        if os.environ.get("HOOP_REQUIRE_DASK") == "1":
            raise
        pytest.skip(f"dask.distributed is not importable ({e}): pip install 'dask[distributed]'")
    return dask.distributed


@pytest.fixture
def cli_sweep(tmp_path, hoop_cli):
    """The sweep file and the folder `hoop sweep` wrote for it."""
    sw = tmp_path / "s.toml"
    sw.write_text(SWEEP)
    out = tmp_path / "cli"
    subprocess.run([hoop_cli, "sweep", str(sw), "--out", str(out), "--jobs", "2"], check=True, capture_output=True)
    return sw, out


def same_folder(a, b):
    assert (a / "results.csv").read_bytes() == (b / "results.csv").read_bytes()
    for g in GRIDS:
        assert (a / g).read_bytes() == (b / g).read_bytes(), g


def test_dask_local_cluster_gives_the_cli_results_byte_for_byte(tmp_path, cli_sweep):
    dd = distributed()
    sw, cli = cli_sweep
    specs = hoop.sweep_plan(sw)
    assert [s["index"] for s in specs] == list(range(12))
    t0 = time.perf_counter()
    with dd.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster, dd.Client(cluster) as client:
        started = time.perf_counter() - t0
        futures = client.map(hoop.run_spec, specs, pure=False)
        results = client.gather(futures)
        workers = {w for ws in client.who_has(futures).values() for w in ws}
    took = time.perf_counter() - t0
    print(
        f"dask LocalCluster (2 worker processes): up in {started:.1f} s, 12 runs on "
        f"{len(workers)} workers, {took:.1f} s in all",
        file=sys.stderr,
    )
    text = hoop.sweep_collect(results[::-1], out=tmp_path / "dask")
    assert text == (cli / "results.csv").read_text()
    same_folder(cli, tmp_path / "dask")


def test_any_executor_and_the_spec_and_result_dicts(tmp_path, cli_sweep):
    sw, cli = cli_sweep
    specs = hoop.sweep_plan(sw)
    s = specs[5]
    assert s["values"] == [0.1, 0.1] and s["keys"] == ("b*", "tethers.stiffness")
    assert s["shape"] == (3, 4) and s["runs"] == 12 and s["combine"] == "product" and s["mode"] == "rigid"
    assert "tethers.stiffness=0.1" in s["sets"] and s["base_path"] == "<preset separate-baseline>"
    assert pickle.loads(pickle.dumps(s)) == s
    # threads (the GIL is released while a run steps) and a retried task given twice
    with concurrent.futures.ThreadPoolExecutor(2) as ex:
        results = list(ex.map(hoop.run_spec, specs))
    r = results[5]
    assert r["index"] == 5 and r["status"] == "finished"
    assert r["row"] == (cli / "results.csv").read_text().splitlines()[6]
    m = r["metrics"]
    assert m["hinge_angle_deg"] is None and isinstance(m["separation_m"], float) and isinstance(m["steps"], int)
    assert m["steady"] is True and m["status"] == "finished"
    assert hoop.sweep_collect(results + [results[0]]) == (cli / "results.csv").read_text()
    # part of the runs: their rows, no grids
    part = hoop.sweep_collect(results[:3], out=tmp_path / "part")
    assert part.count("\n") == 4 and not (tmp_path / "part" / GRIDS[0]).exists()
    # overrides reach every run, as hoop sweep --set
    longer = hoop.sweep_plan(sw, overrides={"tethers.length": 7.0})
    assert all("tethers.length=7.0" in s["sets"] for s in longer)


def test_spec_and_collect_errors(tmp_path, cli_sweep):
    sw, _ = cli_sweep
    specs = hoop.sweep_plan(sw)
    with pytest.raises(TypeError, match="expected a dict from hoop.sweep_plan"):
        hoop.run_spec("not a spec")
    bad = dict(specs[0])
    del bad["sets"]
    with pytest.raises(ValueError, match="no `sets`"):
        hoop.run_spec(bad)
    bad = dict(specs[0], index=12)
    with pytest.raises(ValueError, match="does not fit a sweep of 12 runs"):
        hoop.run_spec(bad)
    bad = dict(specs[0], sets=["tethers.stifness=1.0"])
    with pytest.raises(ValueError, match="run 0"):
        hoop.run_spec(bad)
    r = hoop.run_spec(specs[0])
    with pytest.raises(ValueError, match="empty"):
        hoop.sweep_collect([])
    with pytest.raises(ValueError, match="another sweep"):
        hoop.sweep_collect([r, dict(r, shape=(4, 3))])
    with pytest.raises(ValueError, match="given twice with different rows"):
        hoop.sweep_collect([r, dict(r, row=r["row"].replace("finished", "diverged"))])
    with pytest.raises(FileNotFoundError):
        hoop.sweep_plan(tmp_path / "missing.toml")
