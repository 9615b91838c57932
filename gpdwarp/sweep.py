"""Ensembles: a grid of scene parameters x seeds as independent runs, on a local process pool or a
Dask distributed cluster, and their aggregation (mean, standard deviation, Student-t 95% intervals,
the power law sigma = a rate^n with its uncertainty) into CSV, markdown and plots.

Each member of a sweep is one run in its own directory `OUT/<case name>-rep<k>` (the case name is
the grid's parameters, as `gpdwarp study` names its runs; k = 0 .. seeds-1 is the replicate
index). Its Weibull seed is derived from the sweep seed and k:

    seed_k = (first 64 bits of SeedSequence(sweep_seed, spawn_key=(k,)).generate_state(2, uint32)) >> 1

(the k-th child of `numpy.random.SeedSequence(sweep_seed).spawn`, cut to 63 bits), and is recorded
in the run's config.json like any parameter. Replicate k has the same seed in every case (common
random numbers: the same strength field at every speed), and adding a case or a seed to a grid
does not change the seeds of the runs already there. A member whose summary.json is complete (and
whose config holds exactly its parameters) is skipped, so an interrupted sweep resumes where it
stopped; a partial run is redone from the start.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import os
import sys
import tomllib
import uuid
from concurrent.futures import as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gpdwarp import paper
from gpdwarp.params import ParameterError, parse_assignments
from gpdwarp.pool import interruptible_pool
from gpdwarp.study import case_name, completed_summary

# summary.json keys that depend on the machine, not on the physics
TIMING_KEYS = ("wall_seconds", "particle_steps_per_second", "resumes")
# per-run figures aggregated per case; "dif" is computed from peak_stress
METRICS = ("crack_initiation_stress", "peak_stress", "peak_strain", "dif", "fragments", "tensile_fraction")
REFERENCE_SPEED = 0.06  # m/s: the quasi-static case of the paper's DIF
BOOTSTRAP_SAMPLES = 2000


def derive_seed(sweep_seed: int, index: int) -> int:
    """The Weibull seed of replicate `index` of a sweep seeded with `sweep_seed` (63-bit, see module doc)."""
    words = np.random.SeedSequence(int(sweep_seed), spawn_key=(int(index),)).generate_state(2, np.uint32)
    return int((int(words[0]) | (int(words[1]) << 32)) >> 1)


def physics(summary: dict) -> dict:
    """A summary without its machine-dependent figures (for comparing runs)."""
    return {k: v for k, v in summary.items() if k not in TIMING_KEYS}


# ----------------------------------------------------------------------------------- the grid


@dataclass
class Member:
    index: int
    case: dict  # the grid's parameters (names the directory, groups the aggregate)
    rep: int
    seed: int
    fixed: dict = field(default_factory=dict)  # parameters common to every member

    @property
    def name(self) -> str:
        return f"{case_name(self.case)}-rep{self.rep}" if self.case else f"rep{self.rep}"

    @property
    def params(self) -> dict:
        return {**self.fixed, **self.case, "seed": self.seed}


@dataclass
class Sweep:
    scene: str
    members: list[Member]
    out: Path
    sweep_seed: int
    seeds: int

    def run_dir(self, m: Member) -> Path:
        return self.out / m.name


def _split_values(text: str) -> list[str]:
    values = [v.strip() for v in text.split(",")]
    if not values or any(v == "" for v in values):
        raise ParameterError(f"--grid value list {text!r} has an empty entry (write key=v1,v2,...)")
    return values


def parse_grid(items: list[str]) -> dict[str, list]:
    """['speed=0.4,2,20', 'omega=5,20'] -> {'speed': ['0.4', '2', '20'], 'omega': ['5', '20']}."""
    grid = {}
    for item in items or []:
        if "=" not in item:
            raise ParameterError(f"--grid {item!r} is not of the form key=v1,v2,...")
        key, values = item.split("=", 1)
        key = key.strip().replace("-", "_")
        if not key:
            raise ParameterError(f"--grid {item!r} has an empty key")
        grid[key] = _split_values(values)
    return grid


def load_sweep_file(path: Path) -> dict:
    """A sweep description from TOML (read as data):

        scene = "ucs"          # optional, default ucs
        seeds = 5              # optional, default 1
        sweep_seed = 1         # optional, default 1
        [grid]                 # lists of values, one axis each
        speed = [0.4, 2, 20]
        omega = [5, 20]
        [set]                  # parameters common to every run
        dx = 0.005
    """
    try:
        data = tomllib.loads(Path(path).read_text())
    except OSError as exc:
        raise ParameterError(f"--config '{path}' cannot be read: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"--config '{path}' is not valid TOML: {exc}") from None
    unknown = set(data) - {"scene", "seeds", "sweep_seed", "grid", "set"}
    if unknown:
        raise ParameterError(f"--config '{path}': unknown entries {sorted(unknown)} "
                             "(known: scene, seeds, sweep_seed, [grid], [set])")
    grid = data.get("grid", {})
    if not isinstance(grid, dict) or not all(isinstance(v, list) and v for v in grid.values()):
        raise ParameterError(f"--config '{path}': [grid] must map parameter names to non-empty lists")
    if not isinstance(data.get("set", {}), dict):
        raise ParameterError(f"--config '{path}': [set] must be a table of parameters")
    return data


def expand(scene: str, grid: dict[str, list] | None = None, seeds: int = 1, sweep_seed: int = 1,
           fixed: dict | None = None, cases: list[dict] | None = None) -> list[Member]:
    """The members of a sweep: the product of `grid` (or the explicit `cases`) x `seeds` replicates,
    every parameter typed and checked by the scene before anything runs."""
    from gpdwarp.scene import get_scene

    cls = get_scene(scene)
    fixed = dict(fixed or {})
    if not isinstance(seeds, int) or seeds < 1:
        raise ParameterError(f"--seeds = {seeds!r} is not accepted: a positive integer is")
    if not isinstance(sweep_seed, int) or sweep_seed < 0:
        raise ParameterError(f"--sweep-seed = {sweep_seed!r} is not accepted: an integer >= 0 is")
    if cases is None:
        grid = grid or {}
        keys = list(grid)
        cases = [dict(zip(keys, combo)) for combo in itertools.product(*(grid[k] for k in keys))]
    for what in [fixed] + cases:
        if "seed" in what:
            raise ParameterError("'seed' is derived from --sweep-seed and the replicate index; "
                                 "set --seeds / --sweep-seed instead of a seed")
    typed_fixed = {k: v for k, v in cls(fixed).p.items() if k in fixed}
    members = []
    for case in cases:
        resolved = cls({**fixed, **case}).p
        typed_case = {k: resolved[k] for k in case}
        for rep in range(seeds):
            members.append(Member(len(members), typed_case, rep, derive_seed(sweep_seed, rep), typed_fixed))
    names = [m.name for m in members]
    if len(set(names)) != len(names):
        raise ParameterError("the grid has repeated values: two runs would share a directory")
    return members


# ------------------------------------------------------------------------------------ execution


def run_member(scene: str, params: dict, run_dir: str, device: str = "cpu", kernel_cache: str | None = None,
               threads: int | None = None) -> dict:
    """One run (in a pool process or on a Dask worker): its summary, also written to run_dir/summary.json.

    A run that fails its guards returns its failed summary (not retried); anything else raises, so a
    Dask task whose worker died is retried on another worker."""
    if threads is not None:
        os.environ.setdefault("GPDWARP_THREADS", str(threads))
    if kernel_cache:
        os.environ["WARP_CACHE_PATH"] = str(kernel_cache)
    import warp as wp

    wp.config.quiet = True
    wp.config.log_level = getattr(wp, "LOG_WARNING", 30)
    if kernel_cache:
        wp.config.kernel_cache_dir = str(kernel_cache)
    wp.init()
    from gpdwarp.runner import Run, SimulationError
    from gpdwarp.scene import get_scene

    _clear_partial(Path(run_dir))
    run = Run(get_scene(scene)(params), Path(run_dir), device=device, force=True, quiet=True)
    try:
        return run.execute()
    except SimulationError as exc:
        try:
            return json.loads((Path(run_dir) / "summary.json").read_text())
        except (OSError, ValueError):
            return {"status": "failed", "error": str(exc)}


RUN_ENTRIES = ("config.json", "history.csv", "summary.json", "frames", "frames.pvd")


def _clear_partial(run_dir: Path) -> None:
    """A run killed before its config.json was written leaves a directory that `--force` does not
    replace (it is not yet a run directory): remove it when it holds nothing but a run's files."""
    if not run_dir.is_dir() or (run_dir / "config.json").exists():
        return
    entries = list(run_dir.iterdir())
    if all(e.name.endswith(".tmp") or e.name in RUN_ENTRIES or e.name.startswith("checkpoint") for e in entries):
        import shutil

        shutil.rmtree(run_dir)


def _cost(scene: str, params: dict) -> float:
    """Simulated time cap: long runs go first so the pool is not left waiting on one at the end."""
    from gpdwarp.scene import get_scene

    try:
        return float(get_scene(scene)(params).duration)
    except Exception:
        return 0.0


def run_sweep(sweep: Sweep, workers: int = 2, device: str = "cpu", scheduler: str | None = None,
              scheduler_file: str | None = None, kernel_cache: str | None = None, retries: int = 2,
              resources: dict | None = None, progress=None, task=None) -> list[dict | None]:
    """Runs every member not already complete; returns the summaries in member order (None where a
    run could not be done: its task failed on every try). `task` replaces run_member (same arguments;
    for tests)."""
    task = task or run_member
    sweep.out.mkdir(parents=True, exist_ok=True)
    out = sweep.out.resolve()
    summaries: list[dict | None] = [None] * len(sweep.members)
    todo = []
    for m in sweep.members:
        done = completed_summary(out / m.name, m.params)
        if done is not None:
            summaries[m.index] = done
        else:
            todo.append(m)
    # replicate by replicate (an interrupted sweep has every case at about the same number of seeds),
    # and within one the longest runs first (the pool is not left waiting on one long run at the end)
    todo.sort(key=lambda m: (m.rep, -_cost(sweep.scene, m.params)))
    if kernel_cache:
        kernel_cache = str(Path(kernel_cache).resolve())
        Path(kernel_cache).mkdir(parents=True, exist_ok=True)
    n_done = len(sweep.members) - len(todo)
    if progress:
        progress(f"{len(sweep.members)} runs, {n_done} complete already, {len(todo)} to do")
    if not todo:
        return summaries

    def finished(m: Member, summary: dict | None, error: str | None = None):
        nonlocal n_done
        n_done += 1
        summaries[m.index] = summary
        if progress:
            progress(_progress_line(n_done, len(sweep.members), m, summary, error))

    if scheduler or scheduler_file:
        from dask.distributed import Client
        from dask.distributed import as_completed as dask_completed

        client = Client(scheduler, timeout="60s") if scheduler else Client(scheduler_file=str(scheduler_file), timeout="60s")
        try:
            futures = {}
            for m in todo:
                fut = client.submit(task, sweep.scene, m.params, str(out / m.name), device, kernel_cache, 1,
                                    key=f"gpdwarp-{m.name}-{uuid.uuid4().hex[:8]}", pure=False, retries=retries,
                                    resources=resources or None)
                futures[fut] = m
            for fut in dask_completed(list(futures)):
                try:
                    finished(futures[fut], fut.result())
                except Exception as exc:  # its worker died more often than allowed, or the run raised
                    finished(futures[fut], None, f"{type(exc).__name__}: {exc}")
        finally:
            client.close()
    else:
        threads = 1 if workers > 1 else None  # parallel runs share the cores
        if threads:
            os.environ.setdefault("GPDWARP_THREADS", "1")
        with interruptible_pool(workers) as pool:
            futures = {pool.submit(task, sweep.scene, m.params, str(out / m.name), device, kernel_cache,
                                   threads): m for m in todo}
            for fut in as_completed(futures):
                try:
                    finished(futures[fut], fut.result())
                except Exception as exc:
                    finished(futures[fut], None, f"{type(exc).__name__}: {exc}")
    return summaries


def _progress_line(k: int, total: int, m: Member, s: dict | None, error: str | None) -> str:
    head = f"  [{k}/{total}] {m.name}:"
    if s is None:
        return f"{head} not done ({error})"
    if s.get("status") != "completed":
        return f"{head} {s.get('status')}: {s.get('error')}"
    return (f"{head} peak {s.get('peak_stress', float('nan')) / 1e6:.1f} MPa, fragments {s.get('fragments')}, "
            f"{s.get('steps')} steps, {s.get('wall_seconds', 0.0):.0f} s")


# ---------------------------------------------------------------------------------- aggregation


def t_interval(values) -> tuple[float, float, float, int]:
    """(mean, sample standard deviation, half-width of the Student-t 95% interval, n); nan where undefined."""
    from scipy import stats

    x = np.asarray([v for v in values if v is not None and np.isfinite(v)], dtype=np.float64)
    n = int(x.size)
    if n == 0:
        return math.nan, math.nan, math.nan, 0
    mean = float(x.mean())
    if n == 1:
        return mean, math.nan, math.nan, 1
    sd = float(x.std(ddof=1))
    return mean, sd, float(stats.t.ppf(0.975, n - 1) * sd / math.sqrt(n)), n


def _rate(case: dict, summary: dict) -> float | None:
    if summary.get("strain_rate") is not None:
        return float(summary["strain_rate"])
    return case["speed"] / paper.SPECIMEN_HEIGHT if "speed" in case else None


def fit_with_uncertainty(rates_by_case: list[float], values_by_case: list[list[float]], samples: int = BOOTSTRAP_SAMPLES,
                         seed: int = 0) -> dict | None:
    """sigma = a rate^n: n and a from the least-squares line through log(case mean) against log(rate);
    the standard error of n from the least-squares fit through every run's log(value); a 95% interval
    of n from a bootstrap over each case's runs (resampled with replacement)."""
    keep = [(r, [v for v in vs if v is not None and v > 0]) for r, vs in zip(rates_by_case, values_by_case)]
    keep = [(r, vs) for r, vs in keep if r and r > 0 and vs]
    if len(keep) < 2:
        return None
    x = np.log([r for r, _ in keep])
    means = np.array([np.mean(vs) for _, vs in keep])
    n, log_a = np.polyfit(x, np.log(means), 1)
    xs = np.concatenate([[xi] * len(vs) for xi, (_, vs) in zip(x, keep)])
    ys = np.log(np.concatenate([vs for _, vs in keep]))
    _, se_n, t_half = _pooled_slope(xs, ys)
    rng = np.random.default_rng(seed)
    boot = np.empty(samples)
    for b in range(samples):
        m = [np.mean(rng.choice(vs, size=len(vs), replace=True)) for _, vs in keep]
        boot[b] = np.polyfit(x, np.log(m), 1)[0]
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return {"a": float(math.exp(log_a)), "n": float(n), "n_se": se_n, "n_ci_low": float(lo), "n_ci_high": float(hi),
            "n_t_low": float(n - t_half), "n_t_high": float(n + t_half), "runs": int(xs.size), "cases": len(keep)}


def _pooled_slope(xs, ys) -> tuple[float, float, float]:
    """Least squares through every run: (slope, its standard error, half-width of its Student-t 95% interval)."""
    from scipy import stats

    xs, ys = np.asarray(xs, dtype=np.float64), np.asarray(ys, dtype=np.float64)
    if xs.size <= 2:
        return math.nan, math.nan, math.nan
    slope, intercept = np.polyfit(xs, ys, 1)
    resid = ys - (slope * xs + intercept)
    sxx = float(((xs - xs.mean()) ** 2).sum())
    se = math.sqrt(float(resid @ resid) / (xs.size - 2) / sxx) if sxx > 0 else math.nan
    return float(slope), se, float(stats.t.ppf(0.975, xs.size - 2) * se)


def aggregate(members: list[Member], summaries: list[dict | None]) -> dict:
    """Per-case statistics, per-run rows and, per group of cases that differ only in speed, the power-law
    fit of peak stress and DIF against strain rate and the trend of fragments with speed."""
    done = [(m, s) for m, s in zip(members, summaries) if s is not None and s.get("status") == "completed"]
    case_keys = []
    by_case: dict[tuple, list[tuple[Member, dict]]] = {}
    for m, s in done:
        key = tuple(m.case.items())
        if key not in by_case:
            case_keys.append(key)
            by_case[key] = []
        by_case[key].append((m, s))

    def group_of(case: dict) -> tuple:
        return tuple((k, v) for k, v in case.items() if k != "speed")

    reference = {}  # group -> mean peak of its REFERENCE_SPEED case
    for key in case_keys:
        case = dict(key)
        if case.get("speed") == REFERENCE_SPEED:
            reference[group_of(case)] = float(np.mean([s["peak_stress"] for _, s in by_case[key]]))

    runs, cases = [], []
    for key in case_keys:
        case = dict(key)
        ref = reference.get(group_of(case))
        per_metric = {k: [] for k in METRICS}
        for m, s in sorted(by_case[key], key=lambda ms: ms[0].rep):
            row = {**case, "rep": m.rep, "seed": m.seed, "strain_rate": _rate(case, s)}
            for k in METRICS:
                v = s["peak_stress"] / ref if k == "dif" and ref else s.get(k) if k != "dif" else None
                row[k] = v
                per_metric[k].append(v)
            row["failure_mode"] = s.get("failure_mode")
            runs.append(row)
        stat = {**case, "strain_rate": _rate(case, by_case[key][0][1]), "runs": len(by_case[key])}
        for k in METRICS:
            mean, sd, ci, n = t_interval(per_metric[k])
            stat.update({f"{k}_mean": mean, f"{k}_std": sd, f"{k}_ci95": ci})
        p = paper.UCS.get((case.get("omega"), case.get("speed")), {}) if "speed" in case else {}
        stat["paper_peak_stress"] = p.get("peak")
        stat["paper_dif"] = paper.DIF.get(case.get("speed")) if case.get("omega") == 20.0 else None
        stat["paper_fragments"] = p.get("fragments")
        cases.append(stat)

    fits = []
    groups = []
    for key in case_keys:
        g = group_of(dict(key))
        if g not in groups:
            groups.append(g)
    for g in groups:
        keys = [k for k in case_keys if group_of(dict(k)) == g and "speed" in dict(k)]
        if len(keys) < 2:
            continue
        rates = [_rate(dict(k), by_case[k][0][1]) for k in keys]
        peaks = [[s["peak_stress"] for _, s in by_case[k]] for k in keys]
        fit = fit_with_uncertainty(rates, peaks)
        frag = _fragment_trend([dict(k)["speed"] for k in keys], [[s.get("fragments") for _, s in by_case[k]] for k in keys])
        if fit is not None:
            ref = reference.get(g)
            fit["a_dif"] = fit["a"] / ref if ref else None
            fits.append({"group": dict(g), "peak_power_law": fit, "fragments_vs_log10_speed": frag})
    return {"cases": cases, "runs": runs, "fits": fits, "missing": [m.name for m, s in zip(members, summaries)
                                                                   if s is None or s.get("status") != "completed"]}


def _fragment_trend(speeds, counts, samples: int = BOOTSTRAP_SAMPLES, seed: int = 0) -> dict | None:
    """Slope of mean fragment count against log10(speed), with a bootstrap 95% interval over runs."""
    keep = [(v, [c for c in cs if c is not None]) for v, cs in zip(speeds, counts)]
    keep = [(v, cs) for v, cs in keep if cs and v > 0]
    if len(keep) < 2:
        return None
    x = np.log10([v for v, _ in keep])
    slope = float(np.polyfit(x, [np.mean(cs) for _, cs in keep], 1)[0])
    rng = np.random.default_rng(seed)
    boot = [np.polyfit(x, [np.mean(rng.choice(cs, size=len(cs))) for _, cs in keep], 1)[0] for _ in range(samples)]
    lo, hi = np.percentile(boot, [2.5, 97.5])
    xs = np.concatenate([[xi] * len(cs) for xi, (_, cs) in zip(x, keep)])
    _, se, t_half = _pooled_slope(xs, np.concatenate([cs for _, cs in keep]))
    return {"slope": slope, "ci_low": float(lo), "ci_high": float(hi), "se": se,
            "t_low": slope - t_half, "t_high": slope + t_half}


def _wider(lo1, hi1, lo2, hi2) -> tuple[float, float]:
    """The union of two intervals, ignoring an undefined one (the verdicts take the more cautious)."""
    los = [v for v in (lo1, lo2) if v is not None and math.isfinite(v)]
    his = [v for v in (hi1, hi2) if v is not None and math.isfinite(v)]
    return (min(los) if los else math.nan), (max(his) if his else math.nan)


def _pm(mean, ci, scale=1.0, digits=1) -> str:
    if mean is None or not math.isfinite(mean):
        return "-"
    text = f"{mean / scale:.{digits}f}"
    return text + (f" ± {ci / scale:.{digits}f}" if ci is not None and math.isfinite(ci) else "")


def _opt(x, scale=1.0, digits=1) -> str:
    if x is None or isinstance(x, str):
        return "-" if x is None else x
    return f"{x / scale:.{digits}f}"


def trend_sentences(agg: dict) -> list[str]:
    """What holds beyond the noise (95% intervals) for each fitted group."""
    out = []
    for f in agg["fits"]:
        fit, frag = f["peak_power_law"], f["fragments_vs_log10_speed"]
        where = ", ".join(f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}" for k, v in f["group"].items())
        where = f" ({where})" if where else ""
        lo, hi = _wider(fit["n_ci_low"], fit["n_ci_high"], fit["n_t_low"], fit["n_t_high"])
        rises = "holds" if lo > 0 else "does not hold beyond the noise"
        within = ("holds" if lo > 0 and hi < 1 / 3 else "does not hold" if hi < 0 or lo > 1 / 3
                  else "is not decided by this ensemble")
        line = (f"Peak stress (and DIF) rising with strain rate{where}: {rises} "
                f"(n = {fit['n']:.3f}, 95% interval [{lo:.3f}, {hi:.3f}]); "
                f"0 < n < 1/3: {within}.")
        if frag is not None:
            flo, fhi = _wider(frag["ci_low"], frag["ci_high"], frag["t_low"], frag["t_high"])
            grows = "holds" if flo > 0 else "is contradicted" if fhi < 0 else "does not hold beyond the noise"
            line += (f" Fragments growing with speed: {grows} (slope {frag['slope']:.2f} fragments per decade of "
                     f"speed, 95% interval [{flo:.2f}, {fhi:.2f}]).")
        out.append(line)
    return out


def markdown(agg: dict, title: str, command: str | None = None, fixed: dict | None = None,
             image: str | None = None) -> str:
    lines = [f"# {title}", ""]
    if command:
        lines += ["Produced by", "", f"    {command}", ""]
    lines += ["Each cell is the mean ± the half-width of its 95% Student-t confidence interval over the seeds "
              "(n runs); stresses in MPa (compression positive), strains in %, tensile fraction in % of particles. "
              f"DIF = peak / mean peak of the {REFERENCE_SPEED:g} m/s case; the paper's figure follows the slash.", ""]
    case_cols = [k for k in (agg["cases"][0] if agg["cases"] else {}) if k not in ("strain_rate", "runs")
                 and not k.startswith("paper_") and not any(k.startswith(m + "_") for m in METRICS)]
    head = ("| " + " | ".join(case_cols) + " | strain rate (1/s) | n | initiation | peak / paper | peak strain | "
            "DIF / paper | fragments / paper | tensile |")
    lines += [head, "|" + "---|" * (head.count("|") - 1)]
    for c in agg["cases"]:
        cells = [f"{c[k]:g}" if isinstance(c[k], float) else str(c[k]) for k in case_cols]
        rate = c["strain_rate"]
        cells += [f"{rate:.2f}" if rate is not None else "-", str(c["runs"]),
                  _pm(c["crack_initiation_stress_mean"], c["crack_initiation_stress_ci95"], 1e6),
                  _pm(c["peak_stress_mean"], c["peak_stress_ci95"], 1e6) + f" / {_opt(c['paper_peak_stress'], 1e6)}",
                  _pm(c["peak_strain_mean"], c["peak_strain_ci95"], 1e-2, 3),
                  _pm(c["dif_mean"], c["dif_ci95"], 1.0, 3) + f" / {_opt(c['paper_dif'], 1.0, 3)}",
                  _pm(c["fragments_mean"], c["fragments_ci95"], 1.0, 1) + f" / {_opt(c['paper_fragments'], 1.0, 0)}",
                  _pm(c["tensile_fraction_mean"], c["tensile_fraction_ci95"], 1e-2, 1)]
        lines.append("| " + " | ".join(cells) + " |")
    if image:
        lines += ["", f"![DIF against strain rate and fragments against speed, 95% intervals]({image})"]
    if agg["fits"]:
        lines += ["", "Power law sigma_peak = a (strain rate [1/s])^n, least squares through log(case mean) "
                      "against log(rate); n ± its standard error (least squares through every run) and its 95% "
                      "bootstrap interval (runs resampled within each case); paper: "
                      f"n = {paper.POWER_LAW_EXPONENT}, Grady and Lipkin: n < 1/3.", ""]
        for f in agg["fits"]:
            fit = f["peak_power_law"]
            where = ", ".join(f"{k} {v:g}" if isinstance(v, float) else f"{k} {v}" for k, v in f["group"].items())
            dif_a = f", DIF = {fit['a_dif']:.3f} rate^n" if fit.get("a_dif") else ""
            lines.append(f"- {where or 'all cases'}: a = {fit['a'] / 1e6:.2f} MPa s^n, n = {fit['n']:.3f} ± "
                         f"{fit['n_se']:.3f}, 95% bootstrap interval [{fit['n_ci_low']:.3f}, {fit['n_ci_high']:.3f}], "
                         f"Student-t [{fit['n_t_low']:.3f}, {fit['n_t_high']:.3f}] "
                         f"({fit['runs']} runs in {fit['cases']} cases){dif_a}.")
        lines += ["", "What holds beyond the noise (an interval here is the union of the bootstrap interval and "
                  "the Student-t interval of the least-squares slope through every run, the more cautious of the two):",
                  ""] + [f"- {s}" for s in trend_sentences(agg)]
    if agg["missing"]:
        lines += ["", f"Not complete (left out): {', '.join(agg['missing'])}."]
    if fixed:
        lines += ["", "Parameters for every run: " + ", ".join(f"{k}={v}" for k, v in fixed.items()) + "."]
    return "\n".join(lines) + "\n"


def plot(agg: dict, path: Path) -> Path:
    """DIF against strain rate (log x, error bars, the power law and its bootstrap band, the paper's
    points) beside fragments against speed (error bars), one row per fitted group."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from gpdwarp.render.plots import dif_vs_strain_rate

    groups = agg["fits"] or [{"group": {}, "peak_power_law": None}]
    fig = Figure(figsize=(11.0, 4.2 * len(groups)))
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(groups), 2, squeeze=False)
    for row, f in zip(axes, groups):
        g = f["group"]
        cs = [c for c in agg["cases"] if all(c.get(k) == v for k, v in g.items()) and "speed" in c]
        cs.sort(key=lambda c: c["speed"])
        label = ", ".join(f"{k} {v:g}" if isinstance(v, float) else f"{k} {v}" for k, v in g.items())
        have_dif = [c for c in cs if c["dif_mean"] is not None and math.isfinite(c["dif_mean"])]
        ax = row[0]
        if have_dif:
            rates = [c["strain_rate"] for c in have_dif]
            difs = [c["dif_mean"] for c in have_dif]
            dif_vs_strain_rate(rates, difs, paper=g.get("omega", 20.0) == 20.0, label="gpdwarp mean", ax=ax)
            ax.errorbar(rates, difs, yerr=[0.0 if not math.isfinite(c["dif_ci95"]) else c["dif_ci95"] for c in have_dif],
                        fmt="none", ecolor="tab:red", capsize=3, label="95% interval")
            fit = f.get("peak_power_law")
            if fit and fit.get("a_dif"):
                xs = np.geomspace(min(rates), max(rates), 100)
                x0 = math.exp(np.mean(np.log(rates)))  # pivot: the band of exponents through the centre of the data
                y0 = fit["a_dif"] * x0 ** fit["n"]
                ax.fill_between(xs, y0 * (xs / x0) ** fit["n_ci_low"], y0 * (xs / x0) ** fit["n_ci_high"],
                                color="tab:red", alpha=0.12, label=f"n 95% interval [{fit['n_ci_low']:.3f}, {fit['n_ci_high']:.3f}]")
            ax.legend(loc="best", fontsize=7)
        ax.set_title(f"DIF against strain rate{' (' + label + ')' if label else ''}", fontsize=9)
        ax = row[1]
        speeds = [c["speed"] for c in cs]
        ax.errorbar(speeds, [c["fragments_mean"] for c in cs],
                    yerr=[0.0 if not math.isfinite(c["fragments_ci95"]) else c["fragments_ci95"] for c in cs],
                    fmt="o", color="tab:red", capsize=3, label="gpdwarp mean ± 95% interval")
        paper_pts = [(c["speed"], c["paper_fragments"]) for c in cs if isinstance(c.get("paper_fragments"), (int, float))]
        if paper_pts:
            ax.plot(*zip(*paper_pts), "s", mfc="none", color="tab:blue", label="paper")
        ax.set_xscale("log")
        ax.set_xlabel("platen speed [m/s]")
        ax.set_ylabel("fragments")
        ax.grid(alpha=0.3, which="both")
        ax.legend(loc="best", fontsize=7)
        ax.set_title(f"fragments against speed{' (' + label + ')' if label else ''}", fontsize=9)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    return path


def write_outputs(agg: dict, out: Path, name: str, title: str, command: str | None = None,
                  fixed: dict | None = None) -> dict[str, Path]:
    """OUT/NAME.csv (per case), NAME-runs.csv (per run), NAME.md, NAME.json (everything), NAME.png."""
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    for key, rows in (("csv", agg["cases"]), ("runs_csv", agg["runs"])):
        path = out / (f"{name}.csv" if key == "csv" else f"{name}-runs.csv")
        if rows:
            with open(path, "w", newline="") as f:
                writer = csv.DictWriter(f, fieldnames=list(rows[0]))
                writer.writeheader()
                writer.writerows(rows)
            paths[key] = path
    paths["md"] = out / f"{name}.md"
    paths["md"].write_text(markdown(agg, title, command, fixed, f"{name}.png" if agg["cases"] else None))
    paths["json"] = out / f"{name}.json"
    paths["json"].write_text(json.dumps(agg, indent=1, default=str))
    if agg["cases"]:
        paths["png"] = plot(agg, out / f"{name}.png")
    return paths


# ------------------------------------------------------------------------------------ commands


def sweep_from_args(args) -> tuple[Sweep, dict]:
    data = load_sweep_file(args.config) if args.config is not None else {}
    scene = args.scene or data.get("scene", "ucs")
    grid = {k: list(v) for k, v in data.get("grid", {}).items()}
    grid.update(parse_grid(args.grid))
    fixed = dict(data.get("set", {}))
    fixed.update(parse_assignments(args.set))
    seeds = args.seeds if args.seeds is not None else data.get("seeds", 1)
    sweep_seed = args.sweep_seed if args.sweep_seed is not None else data.get("sweep_seed", 1)
    members = expand(scene, grid, seeds, sweep_seed, fixed)
    out = args.out or Path("runs") / f"sweep-{scene}"
    typed_fixed = members[0].fixed if members else {}
    return Sweep(scene, members, Path(out), sweep_seed, seeds), typed_fixed


def parse_resources(items: list[str]) -> dict:
    out = {}
    for k, v in parse_assignments(items).items():
        try:
            out[k] = float(v)
        except ValueError:
            raise ParameterError(f"--resource {k}={v!r}: a number is needed (e.g. GPU=1)") from None
    return out


def cmd_sweep(args) -> int:
    if args.workers < 1:
        raise ParameterError(f"--workers = {args.workers} is not accepted: a positive integer is")
    if args.scheduler and args.scheduler_file:
        raise ParameterError("give --scheduler or --scheduler-file, not both")
    sweep, fixed = sweep_from_args(args)
    resources = parse_resources(args.resource)
    say = (lambda text: None) if args.quiet else (lambda text: print(text, flush=True))
    if args.aggregate_only:
        summaries = complete_summaries(sweep)
    else:
        summaries = run_sweep(sweep, workers=args.workers, device=args.device, scheduler=args.scheduler,
                              scheduler_file=args.scheduler_file, kernel_cache=args.kernel_cache, retries=args.retries,
                              resources=resources, progress=say)
    agg = aggregate(sweep.members, summaries)
    command = "gpdwarp " + " ".join(sys.argv[1:]) if sys.argv[1:2] == ["sweep"] else None
    paths = write_outputs(agg, sweep.out, "sweep", f"Sweep of {sweep.scene} (sweep seed {sweep.sweep_seed}, "
                          f"{sweep.seeds} seeds)", command, fixed)
    if not args.quiet:
        print(paths["md"].read_text())
        print("written: " + ", ".join(str(p) for p in paths.values()))
    return 0 if not agg["missing"] else 3


def complete_summaries(sweep: Sweep) -> list[dict | None]:
    """The summaries of the members that are complete already, None for the others (runs nothing)."""
    return [completed_summary(sweep.out / m.name, m.params) for m in sweep.members]


def run_study_ensemble(study: str, cases: list[dict], out: Path, overrides: dict, seeds: int, workers: int = 2,
                       device: str = "cpu", quiet: bool = False, sweep_seed: int = 1, run: bool = True) -> dict:
    """`gpdwarp study NAME --seeds N`: the study's cases x N seeds, aggregated into OUT/ensemble-*.{csv,md,png}."""
    members = expand("ucs", seeds=seeds, sweep_seed=sweep_seed, fixed=overrides, cases=cases)
    sweep = Sweep("ucs", members, out, sweep_seed, seeds)
    say = (lambda text: None) if quiet else (lambda text: print(text, flush=True))
    summaries = run_sweep(sweep, workers=workers, device=device, progress=say) if run else complete_summaries(sweep)
    agg = aggregate(members, summaries)
    name = "ensemble-" + study.removeprefix("ucs-")
    sets = "".join(f" --set {k}={v}" for k, v in overrides.items())
    command = f"gpdwarp study {study} --seeds {seeds}{sets} --out {out}"
    from gpdwarp.study import STUDIES

    paths = write_outputs(agg, out, name, f"Ensemble {study}: {STUDIES[study]['description']}, {seeds} seeds "
                          f"(sweep seed {sweep_seed})", command, members[0].fixed if members else None)
    if not quiet:
        print(paths["md"].read_text())
    return {"aggregate": agg, "paths": paths}


def add_sweep_command(sub) -> None:
    """The `gpdwarp sweep` subcommand (its arguments; cli.py dispatches to cmd_sweep)."""
    sw = sub.add_parser("sweep", help="a grid of parameters x seeds as independent runs (local pool or Dask), aggregated")
    sw.add_argument("scene", nargs="?", default=None, help="scene name (default: the config's, else ucs)")
    sw.add_argument("--config", type=Path, default=None, metavar="FILE",
                    help="sweep description in TOML: scene, seeds, sweep_seed, [grid] lists, [set] parameters")
    sw.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2,...", help="one axis of the grid; repeatable")
    sw.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="parameter for every run; repeatable")
    sw.add_argument("--seeds", type=int, default=None, metavar="N", help="replicates per case, each with a derived seed (default 1)")
    sw.add_argument("--sweep-seed", type=int, default=None, metavar="S", help="seed the run seeds are derived from (default 1)")
    sw.add_argument("--out", type=Path, default=None, help="sweep directory (default runs/sweep-SCENE); complete runs are reused")
    sw.add_argument("--workers", type=int, default=2, help="local parallel runs (processes), default 2")
    sw.add_argument("--device", default="cpu", help="warp device of every run: cpu (default) or cuda:N")
    sw.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="run on this Dask distributed scheduler")
    sw.add_argument("--scheduler-file", default=None, metavar="FILE", help="run on the Dask scheduler of this scheduler file")
    sw.add_argument("--kernel-cache", default=None, metavar="DIR",
                    help="Warp kernel cache shared by all workers (default: the user cache)")
    sw.add_argument("--retries", type=int, default=2, help="Dask: tries again for a run whose task failed (default 2)")
    sw.add_argument("--resource", action="append", default=[], metavar="NAME=AMOUNT",
                    help="Dask: worker resource each run needs, e.g. GPU=1 (workers started with --resources GPU=1)")
    sw.add_argument("--aggregate-only", action="store_true",
                    help="run nothing: aggregate the runs that are complete (e.g. while the sweep runs elsewhere)")
    sw.add_argument("--quiet", action="store_true", help="print nothing but errors")
