"""`gpdwarp calibrate`: the particle-level strength of a user's rock from what the laboratory measured.

A heterogeneous lattice comes out weaker than its particles: its weakest particles fail first, and at a given
omega and dx the specimen's UCS is a fraction of the particles' Weibull scale sigma_c (docs/rocks.md). This
finds the sigma_c at which a slow ucs of the rock meets the laboratory's UCS and, where a UTS is given, the
Hoek-Brown m at which a slow Brazilian disc meets it, as particle-method users calibrate their contact
parameters, and writes the material file (`--params FILE.toml`) a run reads.

Each round runs a ucs (and a brazilian) at the current (sigma_c, m) and moves both at once:

- sigma_c by the ratio of the laboratory's UCS to the measured peak: the 3D Hoek-Brown criterion at fixed m
  and s is homogeneous of degree one in (stress, sigma_c), so the lattice's peak scales with sigma_c up to the
  rate and the waves;
- m so that the criterion's tensile strength (sigma_c / 2)(sqrt(m^2 + 4 s) - m), times the ratio the disc
  had to it, is the laboratory's UTS (the Brazilian strength is taken as the UTS, as the ISRM does).

It stops when both are within the tolerance at the same constants, and says in how many runs; or, not
calibrated (exit code 3), once the disc's sigma_t has not followed a move of the criterion's tension
(disc_follows_the_criterion): under the crack band a disc whose diameter is not large against the rock's
characteristic length E G_I / UTS^2 is a fracture test, its strength set by the fracture energy (docs/rocks.md).
The rock is the user's: the paper's Fangshan marble is given at the particle level (Tables 1 and 2) and keeps
the paper's constants, so a rock without a laboratory UCS is refused.
"""

from __future__ import annotations

import json
import math
import shlex
from dataclasses import dataclass, field
from pathlib import Path

from gpdwarp.core.params import ParameterError, resolve
from gpdwarp.core.rocks import DEFAULT_ROCK, LAB_KEYS, ROCK_PARAMS, hoek_brown_m_for_tension, named_rocks, rock_material

# the slow tests (docs/rocks.md, "Calibration", measures the rate dependence): ucs at 0.4 m/s (6.7 /s over the
# 60 mm prism), stopping once the load is 20% below its peak, where the peak is 1.4% above the rate-free one
# (the peaks at 0.2, 0.4 and 0.8 m/s are linear in the speed); the Brazilian disc at 0.1 m/s, a third of
# its scene's default, where sigma_t is about 2% above its rate-free value (3% more at 0.3 m/s)
UCS_SPEED = 0.4
BRAZILIAN_SPEED = 0.1
UCS_STOP_RATIO = 0.8
# the disc follows the criterion when its sigma_t moves by at least this share of the criterion's tension's move
# (in logarithms; 1 where the disc's strength is a fixed multiple of its particles' tensile strength), judged once the
# criterion's tension has moved by at least FOLLOW_MIN_MOVE between two rounds. At a share f the m step (which takes
# the share to be 1) leaves 1 - f of the disc's error a round: below 1/3 the six rounds of twelve runs cannot bring a
# 30% error within 2% ((2/3)^6 = 0.09), and where the share falls further or turns negative (the disc's strength set
# by the fracture energy) no m meets the UTS
FOLLOW_SHARE = 1.0 / 3.0
FOLLOW_MIN_MOVE = 0.05
# what calibrate sets itself in the runs: not accepted from --set
OWN_KEYS = ("speed", "stop_ratio", "sigma_c", "hb_m")


@dataclass
class Round:
    """One round: the constants and what the lattice gave at them."""
    sigma_c: float
    hb_m: float
    ucs: float | None = None
    uts: float | None = None
    runs: list[str] = field(default_factory=list)


def split_overrides(overrides: dict) -> tuple[dict, dict, dict]:
    """(rock, ucs, brazilian) parameters of the --set / --params keys: the rock's go to both runs, a scene's to
    the scenes that have it; a key neither has, or one calibrate sets itself, is refused naming it."""
    from gpdwarp.run.scene import SCENES

    rock, ucs, brazilian = {}, {}, {}
    for key, value in overrides.items():
        if key in OWN_KEYS:
            raise ParameterError(f"parameter '{key}' is set by gpdwarp calibrate itself (it finds sigma_c and hb_m, "
                                 f"runs the ucs at --ucs-speed and the disc at --brazilian-speed); accepted are the "
                                 f"rock's constants and the parameters of ucs and brazilian but {', '.join(OWN_KEYS)}")
        if key in ROCK_PARAMS:
            rock[key] = value
            continue
        known = False
        for scene, params in (("ucs", ucs), ("brazilian", brazilian)):
            if key in SCENES[scene].params:
                params[key] = value
                known = True
        if not known:
            raise ParameterError(f"parameter '{key}' is not a constant of the rock nor a parameter of ucs or brazilian "
                                 "(see `gpdwarp list`)")
    return rock, ucs, brazilian


def targets(rock: dict) -> tuple[float, float | None, dict]:
    """(the laboratory's UCS, its UTS or None, the resolved rock parameters) of the rock parameters given."""
    p = resolve(ROCK_PARAMS, rock, "calibrate")
    lab = dict(named_rocks()[p["rock"] or DEFAULT_ROCK])
    lab.update({k: p[k] for k in LAB_KEYS if p[k] is not None})
    if lab.get("ucs") is None:
        name = p["rock"] or DEFAULT_ROCK
        raise ParameterError(f"parameter 'ucs' is needed: gpdwarp calibrate fits the particles' strength to the "
                             f"laboratory's UCS, and rock '{name}' has none (--set ucs=VALUE); the paper's "
                             f"{DEFAULT_ROCK} is given at the particle level and keeps the paper's constants")
    return float(lab["ucs"]), (float(lab["uts"]) if lab.get("uts") is not None else None), p


def _tensile(sigma_c: float, m: float, s: float) -> float:
    return 0.5 * sigma_c * (math.sqrt(m * m + 4.0 * s) - m)


def disc_follows_the_criterion(rounds: list, s: float) -> bool | None:
    """Whether the disc's sigma_t moved with the criterion's tensile strength between the last two rounds with a
    Brazilian run (FOLLOW_SHARE of its move, in logarithms, and the same way); None until the tension has moved by
    FOLLOW_MIN_MOVE. calibrate's m step assumes it does (the disc a fixed multiple of its particles' tension)."""
    done = [r for r in rounds if r.uts is not None]
    if len(done) < 2:
        return None
    a, b = done[-2], done[-1]
    moved = math.log(_tensile(b.sigma_c, b.hb_m, s) / _tensile(a.sigma_c, a.hb_m, s))
    if abs(moved) < FOLLOW_MIN_MOVE:
        return None
    return math.log(b.uts / a.uts) / moved >= FOLLOW_SHARE


def calibrate(overrides: dict, out: Path, *, tolerance: float = 0.02, max_runs: int = 12,
              ucs_speed: float = UCS_SPEED, brazilian_speed: float = BRAZILIAN_SPEED, device="cpu",
              say=print, command: str = "") -> dict:
    """Calibrate the rock of `overrides` (rock constants and ucs / brazilian parameters), its runs under
    `out`; write out/material.toml and out/calibration.json, and return what calibration.json holds."""
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios.brazilian import Brazilian
    from gpdwarp.scenarios.ucs import UCS

    if not (0.0 < tolerance < 0.5):
        raise ParameterError(f"--tolerance = {tolerance!r} is not accepted: a share in (0, 0.5) is (0.02 = 2%)")
    if max_runs < 1:
        raise ParameterError(f"--max-runs = {max_runs!r} is not accepted: a count of at least 1 is")
    rock, ucs_p, disc_p = split_overrides(overrides)
    ucs_target, uts_target, p = targets(rock)
    material, _ = rock_material(p)
    s = material.hb_s
    # the runs' rock: the constants given, the laboratory's strengths replaced by the particle-level ones
    fixed = {k: p[k] for k in rock if k not in LAB_KEYS and p[k] is not None}
    fixed["hb_s"] = s
    ucs_p = {**ucs_p, "speed": ucs_speed, "stop_ratio": UCS_STOP_RATIO}
    disc_p = {**disc_p, "speed": brazilian_speed}
    # the scenes check their parameters before anything runs; what the scale depends on is recorded
    first = {**fixed, "sigma_c": material.sigma_c, "hb_m": material.hb_m}
    settings = {"ucs": _settings(UCS({**ucs_p, **first}).p)}
    if uts_target is not None:
        settings["brazilian"] = _settings(Brazilian({**disc_p, **first}).p)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lab = f"UCS {ucs_target / 1e6:.4g} MPa" + (f", UTS {uts_target / 1e6:.4g} MPa" if uts_target else "")
    say(f"gpdwarp calibrate: the laboratory's {lab}; tolerance {100 * tolerance:g}%, at most {max_runs} runs, "
        f"runs in {out}")
    rounds: list[Round] = []
    now = Round(material.sigma_c, material.hb_m)
    runs = 0
    converged = False
    stuck = None
    disc_p_diameter = Brazilian({**disc_p, **first}).p["diameter"] if uts_target is not None else None
    while runs < max_runs:
        rounds.append(now)
        constants = {**fixed, "sigma_c": now.sigma_c, "hb_m": now.hb_m}
        name = f"ucs-{len(rounds)}"
        summary = Run(UCS({**ucs_p, **constants}), out / name, device=device, quiet=True, force=True).execute()
        runs += 1
        now.ucs, now.runs = float(summary["peak_stress"]), [name]
        say(f"  run {runs}: ucs        sigma_c {now.sigma_c / 1e6:8.4g} MPa, m {now.hb_m:6.4g}: peak "
            f"{now.ucs / 1e6:8.4g} MPa, {100 * (now.ucs / ucs_target - 1.0):+6.1f}% of the laboratory's")
        ucs_ok = abs(now.ucs / ucs_target - 1.0) <= tolerance
        uts_ok = True
        if uts_target is not None and runs < max_runs:
            name = f"brazilian-{len(rounds)}"
            summary = Run(Brazilian({**disc_p, **constants}), out / name, device=device, quiet=True,
                          force=True).execute()
            runs += 1
            now.uts = float(summary["tensile_strength"])
            now.runs.append(name)
            say(f"  run {runs}: brazilian  sigma_c {now.sigma_c / 1e6:8.4g} MPa, m {now.hb_m:6.4g}: sigma_t "
                f"{now.uts / 1e6:8.4g} MPa, {100 * (now.uts / uts_target - 1.0):+6.1f}% of the laboratory's")
            uts_ok = abs(now.uts / uts_target - 1.0) <= tolerance
        elif uts_target is not None:
            uts_ok = False
        if ucs_ok and uts_ok:
            converged = True
            break
        follows = disc_follows_the_criterion(rounds, s)
        if follows is not None and not follows:
            a, b = rounds[-2], rounds[-1]
            lch = material.youngs_modulus * material.fracture_energy / uts_target**2
            stuck = (f"the disc's sigma_t does not follow the particles' tensile strength: the criterion's tension "
                     f"went from {_tensile(a.sigma_c, a.hb_m, s) / 1e6:.3g} to {_tensile(b.sigma_c, b.hb_m, s) / 1e6:.3g} "
                     f"MPa and the disc's sigma_t from {a.uts / 1e6:.4g} to {b.uts / 1e6:.4g} MPa. Under the crack band "
                     f"the disc's strength is set by the rock's fracture energy where its characteristic length E G_I / "
                     f"UTS^2 ({1e3 * lch:.3g} mm here; the band spends about 2.4 G_I per crack area on this lattice, "
                     f"docs/fracture.md) is not small against the disc's diameter ({1e3 * disc_p_diameter:.3g} mm): "
                     f"leave out uts (m then comes from m_i)")
            break
        sigma_c = now.sigma_c * ucs_target / now.ucs
        m = now.hb_m
        if uts_target is not None and now.uts is not None:
            # the disc's strength over the criterion's tension, taken to hold at the next constants
            ratio = now.uts / _tensile(now.sigma_c, now.hb_m, s)
            m = hoek_brown_m_for_tension(sigma_c, s, uts_target / ratio)
            if not m > 0.0:
                raise ParameterError(
                    f"the laboratory's UTS {uts_target / 1e6:.4g} MPa cannot be reached with UCS "
                    f"{ucs_target / 1e6:.4g} MPa: the disc gives {ratio:.3g} of the criterion's tension, which would "
                    f"need m <= 0 (accepted: uts below {math.sqrt(s) * sigma_c * ratio / 1e6:.4g} MPa here)")
        now = Round(sigma_c, m)
    last = rounds[-1]
    result = {
        "converged": converged,
        "runs": runs,
        "rounds": [vars(r) for r in rounds],
        "laboratory": {"ucs": ucs_target, "uts": uts_target},
        "sigma_c": last.sigma_c, "hb_m": last.hb_m, "hb_s": s,
        "ucs_measured": last.ucs, "uts_measured": last.uts,
        "ucs_error": last.ucs / ucs_target - 1.0,
        "uts_error": (last.uts / uts_target - 1.0) if (uts_target and last.uts) else None,
        "tolerance": tolerance,
        "stopped_because": stuck,
        "ucs_params": ucs_p, "brazilian_params": disc_p if uts_target is not None else None,
        "settings": settings,
        "command": command,
    }
    (out / "calibration.json").write_text(json.dumps(result, indent=2) + "\n")
    (out / "material.toml").write_text(material_toml(result, fixed, out))
    if converged:
        say(f"calibrated in {runs} runs: sigma_c {last.sigma_c / 1e6:.4g} MPa, m {last.hb_m:.4g}, s {s:g} -> "
            f"{out / 'material.toml'} (gpdwarp run ucs --params {out / 'material.toml'})")
    else:
        said = f"not calibrated: {stuck}" if stuck else f"not calibrated within {max_runs} runs"
        say(f"{said} (the last at {100 * result['ucs_error']:+.1f}% of the UCS"
            + (f", {100 * result['uts_error']:+.1f}% of the UTS" if result["uts_error"] is not None else "")
            + f"); {out / 'material.toml'} holds the last constants")
    return result


# the parameters a calibrated scale belongs to, recorded with it
SETTING_KEYS = ("dx", "omega", "seed", "strength_scaling", "damage_law", "speed")


def _settings(p: dict) -> dict:
    return {k: p[k] for k in SETTING_KEYS if k in p}


def _toml_value(value) -> str:
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(float(value)) if isinstance(value, float) else repr(value)


def material_toml(result: dict, fixed: dict, out: Path) -> str:
    """The material file: a [material] table of the rock's constants and the calibrated ones, with comments
    saying what it was calibrated against and at which settings (the scale belongs to that dx and omega)."""
    settings = result["settings"]
    lab = result["laboratory"]
    reached = f"ucs {result['ucs_measured'] / 1e6:.4g} MPa ({100 * result['ucs_error']:+.1f}%)"
    if result["uts_error"] is not None:
        reached += f", brazilian sigma_t {result['uts_measured'] / 1e6:.4g} MPa ({100 * result['uts_error']:+.1f}%)"
    def show(p):
        return ", ".join(f"{k} = {v}" for k, v in p.items())

    lines = [
        "# the rock calibrated by gpdwarp calibrate (gpdwarp.studies.calibrate.py, docs/rocks.md)",
        f"# command: {result['command']}" if result["command"] else "# command: (from Python)",
        f"# the laboratory's UCS {lab['ucs'] / 1e6:.4g} MPa"
        + (f", UTS {lab['uts'] / 1e6:.4g} MPa" if lab["uts"] else "")
        + f"; the lattice's at these constants: {reached}, after {result['runs']} runs"
        + ("" if result["converged"] else " (NOT within the tolerance)"),
        f"# calibrated with ucs at {show(settings['ucs'])}"
        + (f"; brazilian at {show(settings['brazilian'])}" if "brazilian" in settings else ""),
        "# sigma_c and hb_m are the particles' constants for that dx, omega and strength_scaling: a run at "
        "another needs its own calibration",
        f"# the runs: {out}",
        "",
        "[material]",
    ]
    constants = {**{k: v for k, v in fixed.items() if k not in ("sigma_c", "hb_m", "hb_s")},
                 "sigma_c": result["sigma_c"], "hb_m": result["hb_m"], "hb_s": result["hb_s"]}
    lines += [f"{k} = {_toml_value(v)}" for k, v in constants.items()]
    return "\n".join(lines) + "\n"


def command_line(argv: list[str]) -> str:
    return "gpdwarp " + " ".join(shlex.quote(a) for a in argv)
