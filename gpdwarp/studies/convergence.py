"""`gpdwarp study convergence`: speed against error over resolutions dx = 4, 3, 2, 1.5, 1 mm.

Per resolution: the elastic modulus from ucs-elastic (analytic 32 GPa), the bar-wave speed
(analytic c_0 = 3475 m/s; bar 300 x 12 x 12 mm, pulse width 20 mm, the same physical
problem at every dx) and two ucs fracture runs at 2 m/s, omega 20, seed 1: with the paper's
per-particle Weibull draw (strength_scaling none) and with the volume-scaled one (volume,
gpdwarp/core/heterogeneity.py); peak stress and its change from the previous, coarser resolution.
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


def run_convergence(out: Path, resolutions=RESOLUTIONS, device="cpu", quiet=False) -> list[dict]:
    out.mkdir(parents=True, exist_ok=True)
    rows, previous = [], {}
    for dx in resolutions:
        elastic = Run(UCSElastic({"dx": dx, "strain_end": 2.0e-4}), None, device=device, quiet=True).execute()
        t0 = time.perf_counter()
        wave = bar_wave_speed(dx, length=0.30, section=0.012, width=0.020, device=device)
        wave_seconds = time.perf_counter() - t0
        frac = Run(UCS({"dx": dx, "speed": 2.0, "omega": 20.0, "seed": 1}), None, device=device, quiet=True).execute()
        scaled = Run(UCS({"dx": dx, "speed": 2.0, "omega": 20.0, "seed": 1, "strength_scaling": "volume"}), None,
                     device=device, quiet=True).execute()
        peaks = {"none": frac["peak_stress"], "volume": scaled["peak_stress"]}
        change = {k: None if k not in previous else v / previous[k] - 1.0 for k, v in peaks.items()}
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
            "peak_stress_mpa": peaks["none"] / 1e6,
            "peak_change_from_previous": change["none"],
            "damaged_fraction": frac["damaged_fraction"],
            "weibull_scale_volume_mpa": scaled["weibull_scale"] / 1e6,
            "peak_stress_volume_mpa": peaks["volume"] / 1e6,
            "peak_change_volume": change["volume"],
            "damaged_fraction_volume": scaled["damaged_fraction"],
            "volume_run_wall_seconds": scaled["wall_seconds"],
        }
        previous = peaks
        rows.append(row)
        if not quiet:
            print(f"  dx {dx * 1e3:g} mm: E {row['youngs_modulus_error']:+.2%}, c0 {row['wave_speed_error']:+.2%}, "
                  f"peak {row['peak_stress_mpa']:.1f} MPa (volume-scaled {row['peak_stress_volume_mpa']:.1f}), "
                  f"{row['wall_seconds'] + row['volume_run_wall_seconds']:.0f} s", flush=True)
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
             "docs/benchmarks.md. Errors against the analytic E = 32 GPa and c_0 = 3475 m/s; the ucs run is "
             "2 m/s, omega 20, seed 1, with the paper's per-particle Weibull draw (strength_scaling none) and "
             "with the volume-scaled draw (strength_scaling volume, V_0 = (1.2 mm)^3).", "",
             "| dx (mm) | particles | steps (ucs / elastic) | wall s (first three) | ucs particle-steps/s | E error | nu error | "
             "c_0 error | ucs peak, per particle (MPa) | change | Weibull scale, volume (MPa) | ucs peak, volume (MPa) | change |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]

    def pct(v):
        return "-" if v is None else f"{v:+.1%}"

    for r in rows:
        lines.append(f"| {r['dx_mm']:g} | {r['particles']} | {r['ucs_steps']} / {r['elastic_steps']} | {r['wall_seconds']:.0f} | "
                     f"{r['ucs_particle_steps_per_second'] / 1e6:.2f} M | {r['youngs_modulus_error']:+.2%} | "
                     f"{r['poisson_ratio_error']:+.2%} | {r['wave_speed_error']:+.2%} | {r['peak_stress_mpa']:.1f} | "
                     f"{pct(r['peak_change_from_previous'])} | {r['weibull_scale_volume_mpa']:.1f} | "
                     f"{r['peak_stress_volume_mpa']:.1f} | {pct(r['peak_change_volume'])} |")
    spreads = {k: peak_spread(rows, key) for k, key in (("none", "peak_stress_mpa"), ("volume", "peak_stress_volume_mpa"))}
    if all(v is not None for v in spreads.values()):
        lines += ["", f"Peak spread over dx = {', '.join(f'{d:g}' for d in SPREAD_RESOLUTIONS_MM)} mm (max / min - 1): "
                  f"per-particle draw {spreads['none']:.1%}, volume-scaled draw {spreads['volume']:.1%}."]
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
    changes = [(w, abs(r["peak_change_from_previous"])) for w, r in zip(wall, rows) if r["peak_change_from_previous"] is not None]
    if changes:
        ax.loglog(*zip(*changes), "^-", label="|peak change| (ucs, vs coarser)")
    scaled = [(w, abs(r["peak_change_volume"])) for w, r in zip(wall, rows) if r.get("peak_change_volume") is not None]
    if scaled:
        ax.loglog(*zip(*scaled), "v--", label="|peak change| (ucs, volume-scaled draw)")
    for w, r in zip(wall, rows):
        ax.annotate(f"{r['dx_mm']:g} mm", (w, abs(r["wave_speed_error"])), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.set_xlabel("wall time on this machine [s]")
    ax.set_ylabel("relative error")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
