"""Ensembles (gpdwarp/studies/sweep.py): seeds, grids, statistics, a real Dask LocalCluster, interrupt and resume.

The runs are ucs at dx = 5 mm (480 particles, about a second each) at the fast speeds."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from gpdwarp.cli import main
from gpdwarp.core.params import ParameterError
from gpdwarp.studies.aggregate import aggregate, fit_with_uncertainty, t_interval
from gpdwarp.studies.sweep import Member, derive_seed, expand, load_sweep_file, parse_grid, physics

SMALL = ["--set", "dx=0.005"]


def env():
    e = dict(os.environ)
    e["GPDWARP_THREADS"] = "1"
    return e


def summaries_of(out: Path) -> dict[str, dict]:
    return {p.parent.name: json.loads(p.read_text()) for p in sorted(out.glob("*/summary.json"))}


# ------------------------------------------------------------------------------------ no runs


def test_seeds_are_derived_from_the_sweep_seed_and_the_replicate_index():
    assert derive_seed(1, 0) == derive_seed(1, 0)
    seeds = [derive_seed(1, k) for k in range(50)]
    assert len(set(seeds)) == 50 and all(0 <= s < 2**63 for s in seeds)
    assert derive_seed(2, 0) != derive_seed(1, 0)
    child = np.random.SeedSequence(1).spawn(3)[2].generate_state(2, np.uint32)
    assert derive_seed(1, 2) == (int(child[0]) | int(child[1]) << 32) >> 1  # the documented formula


def test_grid_expands_typed_and_named_by_its_parameters(tmp_path):
    members = expand("ucs", parse_grid(["speed=0.4,2", "omega=5,20"]), seeds=3, sweep_seed=7, fixed={"dx": "0.005"})
    assert len(members) == 12
    assert members[0].name == "speed0.4-omega5-rep0" and members[-1].name == "speed2-omega20-rep2"
    assert members[0].params == {"dx": 0.005, "speed": 0.4, "omega": 5.0, "seed": derive_seed(7, 0)}
    # the same replicate has the same seed in every case, and growing the grid keeps the seeds
    assert {m.seed for m in members if m.rep == 1} == {derive_seed(7, 1)}
    more = expand("ucs", parse_grid(["speed=0.4,2,20", "omega=5,20"]), seeds=4, sweep_seed=7, fixed={"dx": "0.005"})
    by_name = {m.name: m.params for m in more}
    assert all(by_name[m.name] == m.params for m in members)
    toml = tmp_path / "s.toml"
    toml.write_text('scene = "ucs"\nseeds = 3\nsweep_seed = 7\n[grid]\nspeed = [0.4, 2]\nomega = [5, 20]\n[set]\ndx = 0.005\n')
    data = load_sweep_file(toml)
    again = expand(data["scene"], data["grid"], data["seeds"], data["sweep_seed"], data["set"])
    assert [m.params for m in again] == [m.params for m in members]
    for bad in (["speed=2,"], ["speed"], ["speed=-1"], ["nope=1"]):
        with pytest.raises(ParameterError):
            expand("ucs", parse_grid(bad))
    with pytest.raises(ParameterError):
        expand("ucs", {"seed": ["1", "2"]})
    with pytest.raises(ParameterError):
        expand("ucs", {"speed": ["2", "2.0"]})


def test_statistics_student_t_dif_and_power_law():
    from scipy import stats

    mean, sd, ci, n = t_interval([1.0, 2.0, 4.0])
    assert n == 3 and mean == pytest.approx(7 / 3) and sd == pytest.approx(np.std([1, 2, 4], ddof=1))
    assert ci == pytest.approx(stats.t.ppf(0.975, 2) * sd / math.sqrt(3))
    assert math.isnan(t_interval([5.0])[2])
    # exact power law peak = 50 MPa rate^0.1 with +-1% noise: n recovered, interval around it
    rng = np.random.default_rng(3)
    members, summaries = [], []
    for speed in (0.06, 2.0, 20.0):
        for rep in range(4):
            rate = speed / 0.06
            peak = 50e6 * rate**0.1 * (1 + 0.01 * rng.standard_normal())
            members.append(Member(len(members), {"speed": speed, "omega": 20.0}, rep, derive_seed(1, rep)))
            summaries.append({"status": "completed", "peak_stress": peak, "strain_rate": rate, "fragments": rep + int(speed),
                              "crack_initiation_stress": 0.9 * peak, "peak_strain": 0.003, "tensile_fraction": 0.5})
    agg = aggregate(members, summaries)
    ref = np.mean([s["peak_stress"] for s in summaries[:4]])
    assert [c["speed"] for c in agg["cases"]] == [0.06, 2.0, 20.0]
    assert agg["cases"][0]["dif_mean"] == pytest.approx(1.0)
    assert agg["cases"][2]["dif_mean"] == pytest.approx(np.mean([s["peak_stress"] for s in summaries[8:]]) / ref)
    fit = agg["fits"][0]["peak_power_law"]
    assert fit["n"] == pytest.approx(0.1, abs=0.01) and fit["n_ci_low"] < fit["n"] < fit["n_ci_high"]
    assert 0 < fit["n_se"] < 0.01 and fit["a"] == pytest.approx(50e6, rel=0.05)
    assert agg["fits"][0]["fragments_vs_log10_speed"]["ci_low"] > 0
    assert fit_with_uncertainty([1.0], [[1.0]]) is None


# ------------------------------------------------------------------------------------ real runs


def test_dask_local_cluster_sweep_equals_runs_alone(tmp_path):
    """Two worker processes of a real LocalCluster, reached through --scheduler; every run's summary
    equals the same run (same seed) done alone in this process."""
    distributed = pytest.importorskip("dask.distributed")
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios.ucs import UCS

    import warp as wp

    out = tmp_path / "dask"
    cache = Path(wp.config.kernel_cache_dir).parent  # the (warm) user cache; Warp adds its version below DIR
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster:
        code = main(["sweep", "ucs", "--grid", "speed=2,20", "--seeds", "2", "--sweep-seed", "3", *SMALL,
                     "--out", str(out), "--scheduler", cluster.scheduler_address, "--kernel-cache",
                     str(cache), "--quiet"])
    assert code == 0
    got = summaries_of(out)
    assert sorted(got) == ["speed2-rep0", "speed2-rep1", "speed20-rep0", "speed20-rep1"]
    for name, summary in got.items():
        config = json.loads((out / name / "config.json").read_text())
        rep = int(name.rsplit("rep", 1)[1])
        assert config["params"]["seed"] == derive_seed(3, rep)
        alone = Run(UCS(config["params"]), tmp_path / "alone" / name, quiet=True).execute()
        assert summary["status"] == "completed"
        assert physics(summary) == physics(json.loads(json.dumps(alone))), name
    assert (out / "sweep.csv").exists() and (out / "sweep.md").exists() and (out / "sweep.png").stat().st_size > 0


def die_once(scene, params, run_dir, *rest):
    """A Dask task whose worker process dies (os._exit) on its first try at speed 20."""
    marker = Path(run_dir).parent.parent / "died"
    if params["speed"] == 20.0 and not marker.exists():
        marker.write_text(str(os.getpid()))
        os._exit(1)
    from gpdwarp.studies.sweep import run_member

    return run_member(scene, params, run_dir, *rest)


def test_dask_worker_death_loses_only_its_own_run(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    from gpdwarp.studies.sweep import Sweep, run_sweep

    members = expand("ucs", {"speed": ["20", "40"]}, seeds=1, fixed={"dx": "0.005"})
    sweep = Sweep("ucs", members, tmp_path / "out", 1, 1)
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cluster:
        summaries = run_sweep(sweep, scheduler=cluster.scheduler_address, task=die_once)
    assert (tmp_path / "died").exists()  # a worker did die
    assert [s["status"] for s in summaries] == ["completed", "completed"]
    assert sorted(summaries_of(tmp_path / "out")) == ["speed20-rep0", "speed40-rep0"]


def test_interrupted_sweep_resumes_without_redoing_complete_runs(tmp_path):
    args = ["sweep", "ucs", "--grid", "speed=20,40", "--seeds", "2", *SMALL, "--workers", "1", "--quiet"]
    cut = tmp_path / "cut"
    proc = subprocess.Popen([sys.executable, "-m", "gpdwarp", *args, "--out", str(cut)], env=env(), start_new_session=True)
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and proc.poll() is None:
            done = [n for n, s in summaries_of(cut).items() if s.get("status") == "completed"] if cut.exists() else []
            if done:
                break
            time.sleep(0.05)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its pool process, as a lost node would
        proc.wait(timeout=60)
    complete = {n: (cut / n / "summary.json").stat().st_mtime_ns for n, s in summaries_of(cut).items()
                if s.get("status") == "completed"}
    assert 1 <= len(complete) < 4, complete
    assert not (cut / "sweep.csv").exists()

    subprocess.run([sys.executable, "-m", "gpdwarp", *args, "--out", str(cut)], env=env(), check=True, timeout=300)
    assert {n: (cut / n / "summary.json").stat().st_mtime_ns for n in complete} == complete  # not redone
    assert all(s["status"] == "completed" for s in summaries_of(cut).values()) and len(summaries_of(cut)) == 4

    whole = tmp_path / "whole"
    subprocess.run([sys.executable, "-m", "gpdwarp", *args, "--out", str(whole)], env=env(), check=True, timeout=300)
    for name in ("sweep.csv", "sweep-runs.csv"):
        assert (cut / name).read_text() == (whole / name).read_text()
    a, b = json.loads((cut / "sweep.json").read_text()), json.loads((whole / "sweep.json").read_text())
    assert json.dumps(a["fits"]) == json.dumps(b["fits"])

    # a complete run made by other code (its config's code fingerprint differs: a changed default, a kernel)
    # is redone, the others reused: the study of 2026-12-24 after the default law changed had read old runs
    other = next(iter(complete))
    config = json.loads((cut / other / "config.json").read_text())
    config["versions"]["code"] = "other code"
    (cut / other / "config.json").write_text(json.dumps(config))
    before = {n: (cut / n / "summary.json").stat().st_mtime_ns for n in summaries_of(cut)}
    subprocess.run([sys.executable, "-m", "gpdwarp", *args, "--out", str(cut)], env=env(), check=True, timeout=300)
    after = {n: (cut / n / "summary.json").stat().st_mtime_ns for n in summaries_of(cut)}
    assert [n for n in after if after[n] != before[n]] == [other]
    assert (cut / "sweep.csv").read_text() == (whole / "sweep.csv").read_text()


def test_sigterm_to_a_sweep_stops_its_pool_runs_with_checkpoints(tmp_path):
    """SIGTERM to the sweep's own process (not its group) must stop the runs in its pool too
    (gpdwarp/studies/pool.py): each writes a checkpoint and an "interrupted" summary, nothing is left
    running, no aggregate is written, and the exit code is 128 + 15. Runs at 0.4 and 0.5 m/s
    take about 20 s at dx = 5 mm: they are caught once each has recorded 50 rows."""
    out = tmp_path / "out"
    args = ["sweep", "ucs", "--grid", "speed=0.4,0.5", *SMALL, "--workers", "2", "--quiet", "--out", str(out)]
    proc = subprocess.Popen([sys.executable, "-m", "gpdwarp", *args], env=env(), start_new_session=True)
    try:
        deadline = time.monotonic() + 240
        running = {}
        while time.monotonic() < deadline and proc.poll() is None:
            running = {n: s for n, s in summaries_of(out).items() if s.get("status") == "running"} if out.exists() else {}
            rows = [len((out / n / "history.csv").read_text().splitlines()) if (out / n / "history.csv").exists() else 0
                    for n in running]
            if len(running) == 2 and min(rows) > 50:
                break
            time.sleep(0.1)
        assert len(running) == 2, "the two runs did not start"
        os.kill(proc.pid, signal.SIGTERM)
        assert proc.wait(timeout=120) == 128 + signal.SIGTERM
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                os.killpg(proc.pid, 0)  # anything of the sweep's session still there?
            except ProcessLookupError:
                break
            time.sleep(0.2)
        else:
            pytest.fail("pool processes still running after the sweep exited")
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    summaries = summaries_of(out)
    assert sorted(s["status"] for s in summaries.values()) == ["interrupted", "interrupted"], summaries
    assert all((out / n / s["checkpoint"]).exists() for n, s in summaries.items())
    assert not (out / "sweep.csv").exists()


EARLY_SIGNAL_SCRIPT = """
import os, signal, sys
from gpdwarp.run.signals import init_pool_process
init_pool_process()  # what the pool runs first in each of its processes
os.kill(os.getpid(), signal.SIGTERM)  # before any run exists: held, not fatal
from gpdwarp.run.runner import Run, RunInterrupted
from gpdwarp.scenarios.ucs import UCS
try:
    Run(UCS({"dx": 0.005}), sys.argv[1], quiet=True).execute()
except RunInterrupted as exc:
    sys.exit(exc.exit_code)
"""


def test_a_signal_before_the_run_starts_still_gives_a_checkpoint(tmp_path):
    """A pool process signalled while it starts up (before its run has handlers) holds the
    signal; the run takes it and stops after its first step with a checkpoint and an
    "interrupted" summary, as for a signal during the run, and exits 143."""
    out = tmp_path / "early"
    proc = subprocess.run([sys.executable, "-c", EARLY_SIGNAL_SCRIPT, str(out)], capture_output=True, text=True)
    assert proc.returncode == 128 + signal.SIGTERM, proc.stderr[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["signal"] == "SIGTERM" and summary["step"] == 1
    assert (out / summary["checkpoint"]).exists()
