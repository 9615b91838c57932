"""The paper's studies as commands: a list of ucs cases run (in parallel processes), tabulated
next to the paper's figures, with the fitted power law sigma_peak = a (strain rate)^n."""

from __future__ import annotations

import csv
import math
import os
from concurrent.futures import as_completed
from pathlib import Path

import numpy as np

from gpdwarp.core.params import ParameterError
from gpdwarp.studies import paper
from gpdwarp.studies.cases import STUDIES, case_name, completed_summary
from gpdwarp.studies.pool import interruptible_pool

DIFFERENCE_FLAG = 0.30  # the table marks figures more than 30% from the paper's

def _run_case(case: dict, run_dir: str, device: str) -> dict:
    """Worker: one ucs run (a fresh process each, so Warp initialises cleanly)."""
    import warp as wp

    wp.config.quiet = True
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios.ucs import UCS

    summary = Run(UCS(case), Path(run_dir), device=device, force=True, quiet=True).execute()
    return summary


def run_cases(cases: list[dict], out: Path, workers: int, device: str, progress=None) -> list[dict]:
    out.mkdir(parents=True, exist_ok=True)
    results: dict[int, dict] = {}
    todo = []
    for k, case in enumerate(cases):
        done = completed_summary(out / case_name(case), case)
        if done is not None:
            results[k] = done
        else:
            todo.append(k)
    if todo:
        # parallel runs share the cores: one kernel thread each unless the user said otherwise
        if workers > 1:
            os.environ.setdefault("GPDWARP_THREADS", "1")
        with interruptible_pool(workers) as pool:
            futures = {pool.submit(_run_case, cases[k], str(out / case_name(cases[k])), device): k for k in todo}
            for fut in as_completed(futures):
                results[futures[fut]] = fut.result()
                if progress:
                    progress(cases[futures[fut]], results[futures[fut]])
    return [results[k] for k in range(len(cases))]


def power_law(rates, peaks):
    """Least-squares fit of log(peak) = log(a) + n log(rate): returns (a [Pa s^n], n)."""
    n, log_a = np.polyfit(np.log(rates), np.log(peaks), 1)
    return float(math.exp(log_a)), float(n)


def _fmt(x, scale=1.0, digits=1):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    if isinstance(x, str):
        return x
    return f"{x / scale:.{digits}f}"


def _cmp(ours, theirs, scale=1.0, digits=1):
    """'ours / paper' with a flag where they differ by more than DIFFERENCE_FLAG."""
    text = f"{_fmt(ours, scale, digits)} / {_fmt(theirs, scale, digits)}"
    if isinstance(ours, (int, float)) and isinstance(theirs, (int, float)) and ours is not None and theirs:
        if abs(ours / theirs - 1.0) > DIFFERENCE_FLAG:
            text += " **!**"
    return text


def tabulate(study: str, cases: list[dict], summaries: list[dict], overrides: dict) -> tuple[list[dict], str]:
    rows = []
    ref = next((s for c, s in zip(cases, summaries) if c["speed"] == 0.06), None)
    for case, s in zip(cases, summaries):
        p = paper.UCS.get((case["omega"], case["speed"]), {})
        dif = s["peak_stress"] / ref["peak_stress"] if ref else None
        rows.append({
            "speed": case["speed"],
            "omega": case["omega"],
            "strain_rate": case["speed"] / paper.SPECIMEN_HEIGHT,
            "strain_rate_at_peak": s.get("strain_rate_at_peak"),
            "crack_initiation_stress": s.get("crack_initiation_stress"),
            "paper_initiation": p.get("initiation"),
            "peak_stress": s["peak_stress"],
            "paper_peak": p.get("peak"),
            "peak_strain": s["peak_strain"],
            "paper_peak_strain": p.get("peak_strain"),
            "dif": dif,
            "paper_dif": paper.DIF.get(case["speed"]) if case["omega"] == 20.0 else None,
            "fragments": s["fragments"],
            "paper_fragments": p.get("fragments"),
            "tensile_fraction": s["tensile_fraction"],
            "shear_fraction": s["shear_fraction"],
            "damaged_fraction": s["damaged_fraction"],
            "failure_mode": s["failure_mode"],
            "particles": s["particles"],
            "steps": s["steps"],
            "wall_seconds": s["wall_seconds"],
        })
    lines = [f"# Study {study}", "", STUDIES[study]["description"] + ".", "",
             "Each cell reads *gpdwarp / paper*; **!** marks a difference above "
             f"{DIFFERENCE_FLAG:.0%}. Stresses in MPa (compression positive), strains in %.", ""]
    head = ("| speed (m/s) | strain rate (1/s) | strain rate at the peak (1/s) | omega | initiation | peak | peak strain | "
            "DIF | fragments | tensile / shear damaged (% of particles) | failure mode | steps |")
    lines += [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        lines.append(
            f"| {r['speed']:g} | {r['strain_rate']:.2f} | {_fmt(r['strain_rate_at_peak'], 1.0, 2)} | {r['omega']:g} | "
            f"{_cmp(r['crack_initiation_stress'], r['paper_initiation'], 1e6)} | {_cmp(r['peak_stress'], r['paper_peak'], 1e6)} | "
            f"{_cmp(r['peak_strain'], r['paper_peak_strain'], 1e-2, 3)} | {_cmp(r['dif'], r['paper_dif'], 1.0, 3)} | "
            f"{_cmp(r['fragments'], r['paper_fragments'], 1.0, 0)} | "
            f"{100 * r['tensile_fraction']:.1f} / {100 * r['shear_fraction']:.1f} | {r['failure_mode']} | {r['steps']} |")
    if study == "ucs-strain-rate" and len(rows) >= 2:
        a, n = power_law([r["strain_rate"] for r in rows], [r["peak_stress"] for r in rows])
        lines += ["", f"Power law fitted to all speeds: sigma_peak = {a / 1e6:.2f} MPa x (strain rate [1/s])^{n:.3f} "
                      f"(paper: n = {paper.POWER_LAW_EXPONENT}; Grady and Lipkin: n < 1/3)."]
        if all(r["strain_rate_at_peak"] for r in rows):
            a2, n2 = power_law([r["strain_rate_at_peak"] for r in rows], [r["peak_stress"] for r in rows])
            lines += ["", "The platen reaches its speed over `ramp_time`; where the peak comes first, the strain rate at "
                          "the peak (platen speed at the peak time / 0.06 m) is below the nominal one. Fitted against it: "
                          f"sigma_peak = {a2 / 1e6:.2f} MPa x (strain rate at the peak [1/s])^{n2:.3f}."]
    lines += ["", "Parameters other than the defaults of `gpdwarp list`: "
              + (", ".join(f"{k}={v}" for k, v in overrides.items()) or "none") + ".", ""]
    return rows, "\n".join(lines)


def run_study(study: str, out: Path, overrides: dict, workers: int = 2, device: str = "cpu", quiet=False,
              seeds: int | None = None) -> dict:
    if study not in STUDIES:
        raise ParameterError(f"unknown study '{study}' (known: {', '.join(STUDIES)})")
    if seeds is not None:  # an ensemble: every case x `seeds` derived seeds, with confidence intervals (gpdwarp/studies/sweep.py)
        from gpdwarp.studies.sweep import run_study_ensemble

        return run_study_ensemble(study, [dict(c) for c in STUDIES[study]["cases"]], out, overrides, seeds,
                                  workers=workers, device=device, quiet=quiet)
    from gpdwarp.scenarios.ucs import UCS

    cases = []
    for c in STUDIES[study]["cases"]:
        resolved = UCS({**overrides, **c}).p  # typed and validated before anything runs
        cases.append({k: resolved[k] for k in {**overrides, **c}})

    def report(case, summary):
        if not quiet:
            print(f"  {case_name(case)}: peak {summary['peak_stress'] / 1e6:.1f} MPa, "
                  f"fragments {summary['fragments']}, {summary['steps']} steps, {summary['wall_seconds']:.0f} s", flush=True)

    summaries = run_cases(cases, out, workers, device, report)
    rows, markdown = tabulate(study, cases, summaries, overrides)
    with open(out / f"{study}.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (out / f"{study}.md").write_text(markdown)
    if not quiet:
        print(markdown)
    return {"rows": rows, "markdown": markdown}
