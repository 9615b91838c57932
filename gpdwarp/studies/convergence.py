"""`gpdwarp study convergence`: speed against error over resolutions dx = 4, 3, 2, 1.5, 1 mm.

Per resolution: the elastic modulus from ucs-elastic (analytic 32 GPa), the bar-wave speed
(analytic c_0 = 3475 m/s; bar 300 x 12 x 12 mm, pulse width 20 mm, the same physical
problem at every dx) and ucs fracture runs at 2 m/s, omega 20, seed 1 (FRACTURE_VARIANTS): the default
law and the particle law with the paper's per-particle Weibull draw (strength_scaling none), the particle law
with the volume-scaled one (volume, gpdwarp/core/heterogeneity.py); peak stress and its change from the previous, coarser resolution.
Writes a CSV, a markdown table and a plot of error against wall time.
"""

from __future__ import annotations

import csv
import time
from pathlib import Path

from gpdwarp.run.runner import Run
from gpdwarp.scenarios.ucs import UCS
from gpdwarp.scenarios.ucs_elastic import UCSElastic
from gpdwarp.studies.verification import bar_wave_speed

RESOLUTIONS = (4.0e-3, 3.0e-3, 2.0e-3, 1.5e-3, 1.0e-3)
# the peak's spread is reported over these (the resolutions; 4 mm has 5 particles across
# the 20 mm thickness)
SPREAD_RESOLUTIONS_MM = (3.0, 2.0, 1.5, 1.0)


def peak_spread(rows, key: str) -> float | None:
    """max / min - 1 of the peak `key` over the rows at SPREAD_RESOLUTIONS_MM (None if one is missing)."""
    peaks = [r[key] for r in rows if any(abs(r["dx_mm"] - d) < 1e-9 for d in SPREAD_RESOLUTIONS_MM)]
    return max(peaks) / min(peaks) - 1.0 if len(peaks) == len(SPREAD_RESOLUTIONS_MM) else None


# The ucs fracture runs of each resolution: (key, damage law, strength scaling). The default law (the fault
# law) with the paper's draw, the paper's literal law and draw, and that law with the weakest-link draw (the
# retired pair law with it converged: docs/speed-vs-error.md, made at commit 7b80063).
FRACTURE_VARIANTS = (("fault", "fault", "none"), ("particle", "particle", "none"),
                     ("particle_volume", "particle", "volume"))
VARIANT_LABELS = {"fault": "fault law (the default), per-particle draw", "particle": "particle law, per-particle draw",
                  "particle_volume": "particle law, volume-scaled"}


def run_convergence(out: Path, resolutions=RESOLUTIONS, device="cpu", quiet=False) -> list[dict]:
    out.mkdir(parents=True, exist_ok=True)
    rows, previous = [], {}
    for dx in resolutions:
        elastic = Run(UCSElastic({"dx": dx, "strain_end": 2.0e-4}), None, device=device, quiet=True).execute()
        t0 = time.perf_counter()
        wave = bar_wave_speed(dx, length=0.30, section=0.012, width=0.020, device=device)
        wave_seconds = time.perf_counter() - t0
        runs = {}
        for key, law, scaling in FRACTURE_VARIANTS:
            params = {"dx": dx, "speed": 2.0, "omega": 20.0, "seed": 1, "damage_law": law}
            if scaling != "none":
                params["strength_scaling"] = scaling
            runs[key] = Run(UCS(params), None, device=device, quiet=True).execute()
        frac = runs["particle"]
        row = {
            "dx_mm": dx * 1e3,
            "particles": frac["particles"],
            "ucs_steps": frac["steps"],
            "elastic_steps": elastic["steps"],
            "wall_seconds": elastic["wall_seconds"] + wave_seconds + frac["wall_seconds"],
            "ucs_particle_steps_per_second": frac["particle_steps_per_second"],
            "youngs_modulus_error": elastic["youngs_modulus_error"],
            "poisson_ratio_error": elastic["poisson_ratio_error"],
            "wave_speed_error": wave["error"],
            "weibull_scale_volume_mpa": runs["particle_volume"]["weibull_scale"] / 1e6,
        }
        for key, out_run in runs.items():
            peak = out_run["peak_stress"]
            row[f"peak_stress_{key}_mpa"] = peak / 1e6
            row[f"peak_change_{key}"] = None if key not in previous else peak / previous[key] - 1.0
            row[f"damaged_fraction_{key}"] = out_run["damaged_fraction"]
            row[f"wall_seconds_{key}"] = out_run["wall_seconds"]
        previous = {key: r["peak_stress"] for key, r in runs.items()}
        rows.append(row)
        if not quiet:
            peaks = ", ".join(f"{key} {row[f'peak_stress_{key}_mpa']:.1f}" for key in runs)
            print(f"  dx {dx * 1e3:g} mm: E {row['youngs_modulus_error']:+.2%}, c0 {row['wave_speed_error']:+.2%}, "
                  f"peak (MPa) {peaks}, {elastic['wall_seconds'] + wave_seconds + sum(r['wall_seconds'] for r in runs.values()):.0f} s",
                  flush=True)
    with open(out / "speed-vs-error.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (out / "speed-vs-error.md").write_text(markdown(rows))
    plot(rows, out / "speed-vs-error.png")
    return rows


def markdown(rows) -> str:
    lines = ["# Speed against error", "",
             "Made by `gpdwarp study convergence --out runs/convergence` on the machine described in "
             "docs/benchmarks.md. Errors against the analytic E = 32 GPa and c_0 = 3475 m/s; the ucs runs are "
             "2 m/s, omega 20, seed 1: the fault law (the default) and the particle law with the paper's per-particle Weibull draw "
             "(strength_scaling none), the particle law also with the volume-scaled draw (strength_scaling volume, "
             "V_0 = (1.2 mm)^3).", "",
             "| dx (mm) | particles | steps (ucs / elastic) | wall s (first three) | ucs particle-steps/s | E error | nu error | "
             "c_0 error | " + " | ".join(f"peak, {VARIANT_LABELS[k]} (MPa) | change" for k, _, _ in FRACTURE_VARIANTS) + " |",
             "|---|---|---|---|---|---|---|---|" + "---|---|" * len(FRACTURE_VARIANTS)]

    def pct(v):
        return "-" if v is None else f"{v:+.1%}"

    for r in rows:
        peaks = " | ".join(f"{r[f'peak_stress_{k}_mpa']:.1f} | {pct(r[f'peak_change_{k}'])}" for k, _, _ in FRACTURE_VARIANTS)
        lines.append(f"| {r['dx_mm']:g} | {r['particles']} | {r['ucs_steps']} / {r['elastic_steps']} | {r['wall_seconds']:.0f} | "
                     f"{r['ucs_particle_steps_per_second'] / 1e6:.2f} M | {r['youngs_modulus_error']:+.2%} | "
                     f"{r['poisson_ratio_error']:+.2%} | {r['wave_speed_error']:+.2%} | {peaks} |")
    spreads = {k: peak_spread(rows, f"peak_stress_{k}_mpa") for k, _, _ in FRACTURE_VARIANTS}
    if all(v is not None for v in spreads.values()):
        lines += ["", f"Peak spread over dx = {', '.join(f'{d:g}' for d in SPREAD_RESOLUTIONS_MM)} mm (max / min - 1): "
                  + "; ".join(f"{VARIANT_LABELS[k]} {v:.1%}" for k, v in spreads.items()) + "."]
    return "\n".join(lines) + "\n"


def plot(rows, path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.2))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    wall = [r["wall_seconds"] for r in rows]
    ax.loglog(wall, [abs(r["youngs_modulus_error"]) for r in rows], "o-", label="|E error| (ucs-elastic)")
    ax.loglog(wall, [abs(r["wave_speed_error"]) for r in rows], "s-", label="|c_0 error| (bar wave)")
    for (key, _, _), marker in zip(FRACTURE_VARIANTS, ("^-", "v--", "d:")):
        changes = [(w, abs(r[f"peak_change_{key}"])) for w, r in zip(wall, rows) if r[f"peak_change_{key}"] is not None]
        if changes:
            ax.loglog(*zip(*changes), marker, label=f"|ucs peak change| vs coarser ({VARIANT_LABELS[key]})")
    for w, r in zip(wall, rows):
        ax.annotate(f"{r['dx_mm']:g} mm", (w, abs(r["wave_speed_error"])), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.set_xlabel("wall time on this machine [s]")
    ax.set_ylabel("relative error")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
