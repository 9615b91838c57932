"""The three damage laws side by side: the tables of docs/experiments/damage_laws.md.

The pair law was retired on 2026-12-23 (docs/fracture.md, "The scorecard"): its cases here run from commit 7b80063.

NOT part of the package. Runs, each in a fresh process (two at a time, one thread each):
- ucs (omega 20, seed 1, dx 2 mm) at 0.4, 2 and 20 m/s under the particle, pair and phase-field laws;
- the pair law at 2 m/s with one material or law constant changed: G_I x 10 (K_IC 4.74 MPa m^0.5),
  G_II 300 and 30 000 J/m^2, no residual friction, omega 5, and with crack tracking;
- the phase field at 2 m/s with omega 5 and with l = 2 dx;
- the pair law and the phase field at 2 m/s at dx 3 and 1.5 mm (the resolution trend);
- gpdwarp.studies.verification.single_defect under the pair law to 92, 110, 130 and 150 MPa;
- gpdwarp.studies.verification.notched_bar under the pair law and the phase field (500 us);
- nscb at dx 1.5 mm under the three laws.
Material constants are changed by giving the scene a modified Material (gpdwarp.parts.uniaxial builds the
prism with Material() unless told otherwise), the friction through kernels/pairs.py RESIDUAL_FRICTION
(read at every launch), the phase-field length through gpdwarp/core/laws/phasefield.py PHASE_FIELD_LENGTH_RATIO.

    .venv/bin/python docs/experiments/damage_laws.py [--quick] [--out docs/experiments/damage_laws.md]
    # about 40 minutes on 2 cores; --quick: the ucs cases at dx 5 mm only (two minutes)
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path


def ucs_case(label: str, params: dict, material: dict | None = None, friction: float | None = None,
             length_ratio: float | None = None) -> dict:
    os.environ["GPDWARP_THREADS"] = "1"
    import warp as wp

    wp.config.quiet = True
    from gpdwarp.parts import uniaxial
    from gpdwarp.kernels import pairs
    from gpdwarp.core.material import Material
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios.ucs import UCS

    if material:
        uniaxial.Material = lambda: Material(**material)  # noqa: E731 - this process only
    if friction is not None:
        pairs.RESIDUAL_FRICTION = friction
    if length_ratio is not None:
        from gpdwarp.core.laws import phasefield

        phasefield.PHASE_FIELD_LENGTH_RATIO = length_ratio
    t0 = time.perf_counter()
    run = Run(UCS(params), None, quiet=True)
    s = run.execute()
    last = run.history[-1]
    return {"label": label, "law": params.get("damage_law", "particle"), "speed": params.get("speed", 2.0),
            "dx": params.get("dx", 2.0e-3), "peak": s["peak_stress"], "initiation": s["crack_initiation_stress"],
            "damaged": s["damaged_fraction"], "broken": s.get("broken_pair_fraction"), "fragments": s["fragments"],
            "by_size": s.get("fragments_by_min_size"), "largest": s.get("largest_fragment_share"),
            "end_stress": last["compressive_stress"], "end_strain": last["compressive_strain"], "stopped": s["stopped"],
            "balance": (s["energy_balance_error_min"], s["energy_balance_error_max"]), "mode": s["failure_mode"],
            "wall": time.perf_counter() - t0}


def defect_case(stress: float) -> dict:
    os.environ["GPDWARP_THREADS"] = "1"
    import numpy as np

    from gpdwarp.studies.verification import single_defect

    r = single_defect("pair", stress)
    q = r["solver"].pair_softening.numpy()[: r["solver"].model.pair_count]
    failed = r["failed"]
    return {"label": "single defect", "target": stress, "stress": r["stress"], "facets": int(failed.sum()),
            "farthest": float(r["distance"][failed].max()), "broken": int(np.count_nonzero(q >= 1.0) // 2)}


def bar_case(law: str) -> dict:
    os.environ["GPDWARP_THREADS"] = "1"
    import numpy as np

    from gpdwarp.parts.fracture import FractureProbe
    from gpdwarp.studies.verification import notched_bar

    r = notched_bar(damage_law=law)
    model, X = r["model"], r["reference_positions"]
    probe = FractureProbe(model, 1.0, damage_law=law)
    host = {"particle_damage": r["state"].particle_damage.numpy(), **r["solver"].output_arrays()}
    q = probe.pair_state(host)[0]
    off = model.neighbour_offsets.numpy()
    owner = np.repeat(np.arange(model.particle_count), np.diff(off))
    idx = model.neighbour_indices.numpy()[: model.pair_count]
    broken = q >= 1.0
    across = (X[owner, 0] - 0.030) * (X[idx, 0] - 0.030) < 0
    pieces = probe.fragments(host)
    shares = [m / model.particle_mass_host.sum() for m in pieces["masses"]]
    ligament = 0.75 * 0.020 * 0.010
    return {"label": "notched bar", "law": law, "broken": int(broken.sum() // 2), "across": float(across[broken].mean()),
            "pieces": pieces["count"], "shares": shares, "dissipated": r["dissipated"],
            "budget": model.material.fracture_energy * ligament}


def nscb_case(law: str, dx: float = 1.5e-3) -> dict:
    os.environ["GPDWARP_THREADS"] = "1"
    import numpy as np
    import warp as wp

    wp.config.quiet = True
    from gpdwarp.core.laws import law_class
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios.nscb import NSCB

    run = Run(NSCB({"dx": dx, "damage_law": law}), None, quiet=True)
    s = run.execute()
    host = run.host()
    X = run.model.reference_positions_host
    if law == "phasefield":
        crack = host["phase_damage"] >= 0.95
    elif law == "pair":
        crack = law_class("pair").damage_field(run.model, host) >= 0.5
    else:
        crack = host["particle_damage"] != 0
    volume = run.model.particle_count * run.model.dx**3
    return {"label": "nscb", "law": law, "dx": dx, "initiation": s["crack_initiation_time"], "split": s["split_time"],
            "shares": [v / volume for v in s["fragment_volumes"]], "peak_speed": s["peak_crack_speed"],
            "mean_speed": s["mean_crack_speed"],
            "band": float(np.percentile(np.abs(X[crack, 0]), 90)) if crack.any() else None}


def cases(quick: bool):
    base = {"omega": 20.0, "seed": 1}
    out = []
    dx_main = 5.0e-3 if quick else 2.0e-3
    for speed in (0.4, 2.0, 20.0):
        for law in ("particle", "pair", "phasefield"):
            out.append((ucs_case, (f"{law} law", {**base, "speed": speed, "dx": dx_main, "damage_law": law})))
    if quick:
        return out
    pair = {**base, "speed": 2.0, "damage_law": "pair"}
    out += [
        (ucs_case, ("G_I x 10 (K_IC 4.74 MPa m^0.5)", pair, {"fracture_toughness": 4.74e6})),
        (ucs_case, ("G_II 300 J/m^2", pair, {"shear_fracture_energy": 300.0})),
        (ucs_case, ("G_II 30 000 J/m^2", pair, {"shear_fracture_energy": 3.0e4})),
        (ucs_case, ("no residual friction", pair, None, 0.0)),
        (ucs_case, ("omega 5", {**pair, "omega": 5.0})),
        (ucs_case, ("crack tracking", {**pair, "crack_tracking": True})),
    ]
    phase = {**base, "speed": 2.0, "damage_law": "phasefield"}
    out += [
        (ucs_case, ("phase field, omega 5", {**phase, "omega": 5.0})),
        (ucs_case, ("phase field, l = 2 dx", phase, None, None, 2.0)),
    ]
    for law, p in (("pair law", pair), ("phase field", phase)):
        out += [(ucs_case, (f"{law}, dx {dx * 1e3:g} mm", {**p, "dx": dx})) for dx in (3.0e-3, 1.5e-3)]
    out += [(defect_case, (s,)) for s in (92.0e6, 110.0e6, 130.0e6, 150.0e6)]
    out += [(bar_case, ("pair",)), (bar_case, ("phasefield",))]
    out += [(nscb_case, (law,)) for law in ("particle", "pair", "phasefield")]
    return out


def pct(x):
    return "-" if x is None else f"{100 * x:.1f}%"


def mpa(x):
    return "-" if x is None else f"{x / 1e6:.1f}"


def ucs_row(r):
    by = r["by_size"]
    pieces = f"{r['fragments']}" + (f" ({by['5pct_mass']} of >= 5%)" if by else "")
    return (f"| {r['label']} | {r['speed']:g} | {r['dx'] * 1e3:g} | {mpa(r['peak'])} | {mpa(r['initiation'])} | "
            f"{pct(r['damaged'])} | {pct(r['broken'])} | {pieces} | {pct(r['largest'])} | {mpa(r['end_stress'])} at "
            f"{100 * r['end_strain']:.2f}% ({r['stopped']}) | {r['mode']} | {100 * r['balance'][0]:+.2f} .. "
            f"{100 * r['balance'][1]:+.2f}% |")


def report(results: list[dict], command: str) -> str:
    head = ("| case | speed (m/s) | dx (mm) | peak (MPa) | initiation (MPa) | failed particles | broken pairs | "
            "fragments >= 10 particles | largest | stress at the end | failure mode | energy balance |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|")
    ucs = [r for r in results if "peak" in r]
    lines = ["# The damage laws, measured", "", f"Made by `{command}` (docs/experiments/damage_laws.py; omega 20, "
             "seed 1 unless the case says otherwise). 'failed particles': met their criterion (released under the "
             "particle law, a crack facet under the pair law, the damage's onset under the phase field); 'broken "
             "pairs': cohesion spent (pair law) or an end fully damaged, d >= 0.95 (phase field).", "",
             "## ucs under the three laws, and their sensitivities", "", head, *map(ucs_row, ucs), ""]
    defects = [r for r in results if r["label"] == "single defect"]
    if defects:
        lines += ["## A single defect (uniform strength, dx 2 mm, 0.4 m/s, pair law; a run stops at its load or once "
                  "more than 500 particles have failed)", "",
                  "| loaded to | stress reached (MPa) | particles with a facet | farthest from the pore (dx) | pairs broken |",
                  "|---|---|---|---|---|"]
        lines += [f"| {mpa(r['target'])} MPa | {mpa(r['stress'])} | {r['facets']} | {r['farthest']:.1f} | {r['broken']} |"
                  for r in defects]
        lines.append("")
    bars = [r for r in results if r["label"] == "notched bar"]
    if bars:
        lines += ["## A notched bar in tension (60 x 20 x 10 mm, dx 2 mm, ends pulled at 0.2 m/s each, 500 us)", "",
                  "| law | pairs broken | of them across the notch plane | pieces (share of the mass) | "
                  "dissipated (mJ) | G_I x ligament (mJ) |", "|---|---|---|---|---|---|"]
        lines += [f"| {r['law']} | {r['broken']} | {100 * r['across']:.0f}% | {r['pieces']} "
                  f"({', '.join(f'{100 * s:.1f}%' for s in r['shares'])}) | {r['dissipated'] * 1e3:.2f} | "
                  f"{r['budget'] * 1e3:.2f} |" for r in bars]
        lines.append("")
    nscb = [r for r in results if r["label"] == "nscb"]
    if nscb:
        lines += ["## NSCB (dx 1.5 mm, omega 20, seed 1, head at 2.25 m/s; paper: initiation at about 45 us, peak crack "
                  "speed 750 m/s, two halves by 200 us)", "",
                  "| law | initiation (us) | split (us) | pieces (share of the disc) | peak / mean crack speed (m/s) | "
                  "90% of the crack within (mm of the notch axis) |", "|---|---|---|---|---|---|"]
        for r in nscb:
            split = "-" if r["split"] is None else f"{r['split'] * 1e6:.0f}"
            mean = "-" if r["mean_speed"] is None else f"{r['mean_speed']:.0f}"
            band = "-" if r["band"] is None else f"{r['band'] * 1e3:.1f}"
            lines.append(f"| {r['law']} | {r['initiation'] * 1e6:.1f} | {split} | "
                         f"{', '.join(f'{100 * v:.1f}%' for v in r['shares'])} | {r['peak_speed']:.0f} / {mean} | {band} |")
        lines.append("")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    todo = cases(args.quick)
    # a fresh process per case: a case's modified Material or friction must not reach the next one
    with ProcessPoolExecutor(max_workers=2, max_tasks_per_child=1) as pool:
        futures = [pool.submit(fn, *a) for fn, a in todo]
        results = []
        for f in futures:
            results.append(f.result())
            print(results[-1], flush=True)
    command = "python docs/experiments/damage_laws.py" + (" --quick" if args.quick else "")
    text = report(results, command)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    sys.exit(main())
