"""Robustness: validated input, guards on hard cases, exact checkpoint and restart, nothing lost.

Every hard case asserts a figure (docs/robustness.md has the measured values). Sizes fit a
two-core CI machine: the whole file runs in about two minutes on a CPU; the 100,000-step
vibration is of a 54-particle bar. Solvers here run their pair kernels on one host thread
(GPDWARP_THREADS=1): for tiny models the thread pool costs more than it gains, and results
are bit-identical for any thread count.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from gpdwarp import GPDSolver, Material, ModelBuilder
from gpdwarp.run import checkpoint as ckpt
from gpdwarp.cli import main
from gpdwarp.core.geometry import cuboid, face_layer
from gpdwarp.core.params import ParameterError, check_material
from gpdwarp.core.params_file import load_params_file
from gpdwarp.run.recorders import read_history
from gpdwarp.run.guards import Guard
from gpdwarp.run.rundir import prepare_run_dir
from gpdwarp.run.runner import Run, RunInterrupted, SimulationError
from gpdwarp.scenarios.ucs import UCS
from gpdwarp.scenarios.ucs_elastic import UCSElastic
from gpdwarp.run.scene import Scene
from helpers import block, reference_positions, set_displacement, total_energy
from test_waves import roughness

EPS32 = float(np.finfo(np.float32).eps)  # 1.19e-7, twice the unit round-off of float32
MAT = Material()
TINY_UCS = {"dx": 0.005}  # 10 x 12 x 4 = 480 particles


@pytest.fixture(autouse=True)
def one_thread(monkeypatch):
    monkeypatch.setenv("GPDWARP_THREADS", "1")


def cli(*argv) -> tuple[int, str, str]:
    """gpdwarp's main() in this process: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def assert_clear_refusal(code: int, err: str, *words: str) -> None:
    assert code == 2, (code, err)
    assert "Traceback" not in err
    assert err.startswith("gpdwarp: error: ") or ("usage:" in err and "error:" in err), err
    for w in words:
        assert w in err, (w, err)


def subprocess_env():
    import os

    return {**os.environ, "GPDWARP_THREADS": "1"}


# ---------------------------------------------------------------------------- validated input


@pytest.mark.parametrize(
    "assignment, words",
    [
        ("dx=-1", ["'dx'", "'-1'", "out of range", "accepted is", "[m]"]),
        ("dx=abc", ["'dx'", "'abc'", "is not a finite number"]),
        ("omega=nan", ["'omega'", "'nan'", "finite number"]),
        ("speed=inf", ["'speed'", "'inf'"]),
        ("speed=0", ["'speed'", "0 < value"]),
        ("seed=1.5", ["'seed'", "'1.5'", "an integer"]),
        ("speeed=3", ["unknown parameter", "'speeed'", "did you mean 'speed'?"]),
        # over a third of the 20 mm side: the check of the prism's size says so (ucs takes its size)
        ("dx=0.009", ["'dx'", "0.009", "20 mm side", "dx <= 0.006667 m"]),
        ("dx", ["--set 'dx'", "key=value"]),
    ],
)
def test_bad_parameter_stops_before_anything_is_written(tmp_path, assignment, words):
    out = tmp_path / "run"
    code, _, err = cli("run", "ucs", "--set", assignment, "--out", out)
    assert_clear_refusal(code, err, *words)
    assert not out.exists()
    code, _, err = cli("validate", "ucs", "--set", assignment)
    assert_clear_refusal(code, err, *words)


def test_params_file_is_data_toml_and_json(tmp_path):
    good = tmp_path / "p.toml"
    good.write_text('dx = 0.005\nspeed = 4\nomega = "none"\n')
    assert load_params_file(good) == {"dx": 0.005, "speed": 4, "omega": "none"}
    code, out, err = cli("validate", "ucs", "--params", good, "--set", "speed=8")
    assert code == 0, err
    assert "speed = 8.0" in out and "omega = None" in out  # --set overrides the file
    # a run's config.json is a params file: its params table, its scene checked
    cfg = tmp_path / "config.json"
    cfg.write_text(json.dumps({"scene": "ucs", "params": {"dx": 0.005, "omega": None}, "material": {"density": 1}}))
    assert cli("validate", "ucs", "--params", cfg)[0] == 0
    assert_clear_refusal(*cli("validate", "ucs-elastic", "--params", cfg)[::2], "scene 'ucs', not 'ucs-elastic'")
    # code is not evaluated: it is a string that is not a number
    evil = tmp_path / "evil.toml"
    evil.write_text("dx = \"__import__('os').system('touch pwned')\"\n")
    assert_clear_refusal(*cli("validate", "ucs", "--params", evil)[::2], "'dx'", "is not a finite number")
    for text, words in [
        ("dx = [1, 2]\n", ["not a scalar"]),
        ("dx = = 3\n", ["is not valid TOML"]),
        ("[table]\nx = 1\n", ["not a scalar"]),
    ]:
        bad = tmp_path / "bad.toml"
        bad.write_text(text)
        assert_clear_refusal(*cli("validate", "ucs", "--params", bad)[::2], *words)
    bad = tmp_path / "bad.json"
    bad.write_text("[1, 2]")
    assert_clear_refusal(*cli("validate", "ucs", "--params", bad)[::2], "table of key = value")
    assert_clear_refusal(*cli("validate", "ucs", "--params", tmp_path / "missing.toml")[::2], "cannot be read")
    (tmp_path / "p.yaml").write_text("dx: 0.005\n")
    assert_clear_refusal(*cli("validate", "ucs", "--params", tmp_path / "p.yaml")[::2], ".toml and .json")


def test_validate_writes_nothing_and_checks_the_run_directory(tmp_path):
    code, out, _ = cli("validate", "ucs", "--set", "dx=0.005", "--out", tmp_path / "new")
    assert code == 0 and "ucs: valid" in out and "480 particles" in out
    assert not (tmp_path / "new").exists()
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "notes.txt").write_text("mine")
    assert_clear_refusal(*cli("validate", "ucs", "--set", "dx=0.005", "--out", tmp_path / "old")[::2], "--force")
    # --force replaces run directories only, never a folder of other files
    assert_clear_refusal(
        *cli("validate", "ucs", "--set", "dx=0.005", "--out", tmp_path / "old", "--force")[::2],
        "not a gpdwarp run directory",
    )
    with pytest.raises(ParameterError):
        prepare_run_dir(tmp_path / "old", force=True)
    assert (tmp_path / "old" / "notes.txt").read_text() == "mine"


def test_material_and_resolution_checks():
    for bad, key in [
        (Material(youngs_modulus=0.0), "youngs_modulus"),
        (Material(poisson_ratio=0.5), "poisson_ratio"),
        (Material(poisson_ratio=-1.0), "poisson_ratio"),
        (Material(density=-1.0), "density"),
    ]:
        with pytest.raises(ParameterError, match=f"material.{key}"):
            check_material(bad)
    check_material(Material(poisson_ratio=-0.5))

    class Plate(Scene):
        name = "test-plate"
        duration = 1e-6

        def build(self, device):
            b = ModelBuilder(MAT, 2e-3)
            b.add_particles(cuboid((0.02, 0.02, 0.004), 2e-3))  # two layers thick
            return b.finalize(device), {}

    with pytest.raises(ParameterError, match=r"'dx'.*2 particle layer\(s\).*along z"):
        Run(Plate(), None, quiet=True)


def test_dt_above_the_stable_step_is_refused_and_099_runs_stably(tmp_path):
    """1.5 x the stable step is refused with the stable value named; 0.99 x runs the tiny
    ucs-elastic scene to its end through every guard, the energy balanced to 2% once loaded."""
    scene = UCSElastic({"dx": 0.005, "strain_end": 1.0e-4, "ramp_time": 1.0e-5})
    stable = 0.3 * 0.005 / MAT.p_wave_speed
    with pytest.raises(ParameterError, match=r"--dt = .* exceeds the stable time step 4\.0685e-07 s"):
        Run(scene, tmp_path / "no", dt=1.5 * stable)
    assert not (tmp_path / "no").exists()
    code, _, err = cli("run", "ucs-elastic", "--set", "dx=0.005", "--dt", 1.5 * stable, "--out", tmp_path / "no")
    assert_clear_refusal(code, err, "exceeds the stable time step", "accepted is 0 < dt <=")
    assert_clear_refusal(*cli("validate", "ucs-elastic", "--dt=-1e-7")[::2], "'--dt'", "0 < value")
    run = Run(UCSElastic({"dx": 0.005, "strain_end": 1.0e-4, "ramp_time": 1.0e-5}), None, dt=0.99 * stable, quiet=True)
    summary = run.execute()
    assert summary["status"] == "completed" and summary["dt"] == pytest.approx(0.99 * stable)
    err = np.array([r["energy_balance_error"] for r in run.history if r["external_work"] > 0.0])
    print(f"dt = 0.99 x stable: {summary['steps']} steps, energy balance error {err.min():+.2e} .. {err.max():+.2e}")
    assert np.abs(err[len(err) // 4 :]).max() < 0.02  # measured 1.2%


# property-based: random malformed input to the parse / validate layer, in this process

UCS_PARAMS = UCS.params


def rejected(key: str, value) -> bool:
    try:
        UCS_PARAMS[key].convert(key, value)
    except ParameterError:
        return True
    return False


def out_of_range(param):
    """Numbers outside the accepted range (by construction, not by asking the code under test)."""
    if param.kind is int:
        return st.one_of(st.integers(max_value=int(param.low) - 1), st.integers(min_value=int(param.high) + 1))
    options = []
    if param.low is not None:
        options.append(
            st.floats(max_value=param.low, allow_nan=False, allow_infinity=False, exclude_max=not param.low_open)
        )
    if param.high is not None:
        options.append(
            st.floats(min_value=param.high, allow_nan=False, allow_infinity=False, exclude_min=not param.high_open)
        )
    return st.one_of(*options)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_random_malformed_parameters_give_the_message_and_exit_2(data):
    kind = data.draw(st.sampled_from(["range", "text", "unknown", "assignment", "option"]))
    if kind == "range":
        key = data.draw(st.sampled_from([k for k, p in UCS_PARAMS.items() if p.low is not None or p.high is not None]))
        value = data.draw(out_of_range(UCS_PARAMS[key]))
        argv, words = [f"--set={key}={value!r}"], [f"parameter '{key}'", "out of range", "accepted is"]
    elif kind == "text":
        key = data.draw(st.sampled_from(list(UCS_PARAMS)))
        value = data.draw(st.text(st.characters(blacklist_characters="\x00"), max_size=30))
        assume(rejected(key, value.strip()))
        argv, words = [f"--set={key}={value}"], [f"parameter '{key}'"]
    elif kind == "unknown":
        key = data.draw(st.text(st.characters(blacklist_characters="=\x00"), min_size=1, max_size=20))
        assume(key.strip() and key.strip().replace("-", "_") not in UCS_PARAMS)
        argv, words = [f"--set={key}=1"], ["unknown parameter", "known: "]
    elif kind == "assignment":
        item = data.draw(st.text(st.characters(blacklist_characters="=\x00"), max_size=20))
        argv, words = [f"--set={item}"], ["key=value"]
    else:
        option = data.draw(st.sampled_from(["--dt", "--frame-every", "--checkpoint-every"]))
        value = data.draw(
            st.one_of(
                st.text(st.characters(blacklist_characters="\x00"), max_size=20),
                st.floats(max_value=0.0).map(repr),
                st.sampled_from(["nan", "inf", "-inf", "1e400"]),
            )
        )
        try:
            number = float(value)
            assume(
                not (math.isfinite(number) and number > 0.0) and not (option == "--checkpoint-every" and number == 0.0)
            )
        except ValueError:
            assume(value.strip().lower() not in ("none", "auto", ""))
        argv, words = [f"{option}={value}"], [option]
    code, _, err = cli("validate", "ucs", *argv)
    assert_clear_refusal(code, err, *words)


@settings(max_examples=100, deadline=None)
@given(content=st.binary(max_size=200), suffix=st.sampled_from([".toml", ".json"]))
def test_random_params_files_never_give_a_traceback(tmp_path_factory, content, suffix):
    path = tmp_path_factory.getbasetemp() / f"random{suffix}"
    path.write_bytes(content)
    code, _, err = cli("validate", "ucs", "--params", path, "--set", "dx=0.005", "--quiet")
    assert code in (0, 2), err
    if code == 2:
        assert_clear_refusal(code, err, "--params" if "parameter" not in err else "parameter")


# ---------------------------------------------------------------------------- guards


def inject(run: Run, at_step: int, change) -> None:
    """Call change(state) right after the solver has produced step `at_step`."""
    original = run.solver.step

    def step(a, b, dt):
        original(a, b, dt)
        if b.step == at_step:
            change(b)

    run.solver.step = step


def test_guard_failure_leaves_a_readable_run_directory(tmp_path, capsys):
    """A non-finite velocity at step 40: stop naming step, time, field and particle; write the
    last good frame, a diagnostic VTK of the particle, a failure checkpoint, a failed summary."""
    import meshio

    out = tmp_path / "run"
    run = Run(UCS({**TINY_UCS, "speed": 4.0}), out, quiet=True, frame_interval=1e-4, checkpoint_interval=5e-6)
    victim = 123

    def poison(state):
        v = state.particle_velocity.numpy()
        v[victim, 1] = np.nan
        state.particle_velocity.assign(v)

    inject(run, 40, poison)
    with pytest.raises(SimulationError) as info:
        run.execute()
    exc = info.value
    assert f"particle {victim}" in str(exc) and "non-finite particle_velocity" in str(exc) and "at step 40" in str(exc)
    assert exc.field == "particle_velocity" and exc.step == 40 and exc.particles.tolist() == [victim]
    assert "error termination" in capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert (
        summary["status"] == "failed" and summary["failure"]["particle"] == victim and summary["failure"]["step"] == 40
    )
    diag = meshio.read(out / summary["files"]["diagnostic"])
    assert diag.point_data["particle_id"].tolist() == [victim] and np.isnan(diag.point_data["velocity"][0, 1])
    meta, arrays = ckpt.read_checkpoint(out / summary["files"]["failed_state"])
    assert meta["resumable"] is False and np.isnan(arrays["state.particle_velocity"][victim, 1])
    # the outputs stay readable: the history up to the last good record, the .pvd with the last good frame
    rows = read_history(out / "history.csv")
    assert rows and rows[-1]["step"] == summary["last_good"]["step"] < 40
    assert all(np.isfinite(list(r.values())).all() for r in rows)
    files = [d.get("file") for d in ET.parse(out / "frames.pvd").getroot().iter("DataSet")]
    assert summary["files"]["last_good_frame"] in files
    # the periodic checkpoint before the failure is there to resume from (or to inspect)
    meta, _ = ckpt.read_checkpoint(out / ckpt.CHECKPOINT_NAME)
    assert meta["resumable"] and meta["step"] < 40


@pytest.mark.parametrize("case", ["platen", "domain", "speed", "energy"])
def test_guards_name_what_broke(case):
    run = Run(UCSElastic({"dx": 0.005, "strain_end": 1.0e-4, "ramp_time": 1.0e-5}), None, quiet=True)
    X = run.model.reference_positions_host
    top = int(np.argmax(X[:, 1]))
    r = run.model.particle_radius

    def change(state):
        u, v = state.particle_displacement.numpy(), state.particle_velocity.numpy()
        if case == "platen":
            u[top, 1] += 2.5 * r  # its centre 1.5 r beyond the top platen
        elif case == "domain":
            u[top] = (0.0, 100.0, 0.0)
        elif case == "speed":
            v[top] = (0.0, 1.2 * MAT.p_wave_speed, 0.0)
        else:
            v[:] = (50.0, 0.0, 0.0)  # 200 J of kinetic energy from nowhere
        state.particle_displacement.assign(u)
        state.particle_velocity.assign(v)

    inject(run, 10, change)
    with pytest.raises(SimulationError) as info:
        run.execute()
    text, field = str(info.value), info.value.field
    print(text)
    expected = {
        "platen": ("plane top", "passed through plane 'top'"),
        "domain": ("particle_displacement", "left the domain"),
        "speed": ("particle_velocity", "exceeds the P-wave speed"),
        "energy": ("energy_balance_error", "energy balance"),
    }
    assert field == expected[case][0] and expected[case][1] in text
    if case != "energy":
        assert f"particle {top}" in text


# ---------------------------------------------------------------------------- hard cases

# 40 m/s impact: energy_balance_error stays within these after the first microsecond (2.5 steps).
# Measured at dx = 5 mm, omega 5, seeds 1 and 2: +0.004 .. +0.055 (with the damage dissipation
# and re-forming energy booked on the step path; -0.092 .. +0.054 with the former host-side
# estimate). The bounds leave the measured range a margin of about half its width.
IMPACT_ENERGY_BOUNDS = (-0.03, 0.08)


@pytest.mark.parametrize("seed", [1, 2])
def test_platen_impact_40_m_per_s_omega_5(tmp_path, seed):
    """The platen strikes at 40 m/s (no ramp) and drives on 12 mm into the omega 5 specimen:
    the state stays finite, no particle passes a platen (the largest overlap is reported),
    and the energy balance error is reported in history.csv and stays within the bounds."""
    scene = UCS(
        {**TINY_UCS, "speed": 40.0, "omega": 5.0, "seed": seed, "ramp_time": 0.0, "stop_ratio": 0.0, "strain_cap": 0.2}
    )
    run = Run(scene, tmp_path / "impact", quiet=True, frame_interval=1e-4)
    summary = run.execute()
    assert summary["status"] == "completed" and summary["damaged_fraction"] > 0.5
    rows = read_history(tmp_path / "impact" / "history.csv")
    assert len(rows) == len(run.history) and all(np.isfinite(list(r.values())).all() for r in rows)
    err = np.array([r["energy_balance_error"] for r in rows])
    t = np.array([r["time"] for r in rows])
    overlap = max(r["max_rigid_overlap"] for r in rows)
    late = err[t >= 1.0e-6]
    print(
        f"seed {seed}: {summary['steps']} steps, energy balance error {late.min():+.3f} .. {late.max():+.3f} "
        "after 1 us "
        f"(first steps down to {err.min():+.3f}), largest platen overlap {overlap / run.model.dx:.3f} dx, "
        f"fastest particle {max(r['max_speed'] for r in rows):.0f} m/s, damage dissipation "
        f"{rows[-1]['damage_dissipation']:.1f} J of {rows[-1]['external_work']:.1f} J work"
    )
    assert IMPACT_ENERGY_BOUNDS[0] < late.min() and late.max() < IMPACT_ENERGY_BOUNDS[1]
    assert overlap < run.model.particle_radius  # no centre ever reached a platen; passing needs 2 r


def stretched_bar(target: float, duration: float = 60.0e-6):
    """A 40 x 6 x 6 mm bar (dx = 2 mm, 180 particles) stretched along x at a constant strain rate
    to `target` x the uniaxial tensile strength: a linear velocity field, the end layers moved
    with it (prescribed, elastic only), damage on elsewhere. Returns the history of the run."""
    dx, length = 2.0e-3, 0.040
    builder = ModelBuilder(MAT, dx)
    builder.add_particles(cuboid((length, 0.006, 0.006), dx))
    X0 = np.concatenate(builder._positions)
    ends = face_layer(X0, 0, "min", dx) | face_layer(X0, 0, "max", dx)
    model = builder.finalize("cpu", breakable=~ends)
    solver = GPDSolver(model, damage=True)
    X = reference_positions(model)
    xc = 0.5 * (X[:, 0].min() + X[:, 0].max())
    rate = target * MAT.uniaxial_tensile_strength / MAT.youngs_modulus / duration
    v0 = np.zeros_like(X)
    v0[:, 0] = rate * (X[:, 0] - xc)
    a, b = model.state(), model.state()
    a.particle_velocity.assign(v0.astype(np.float32))
    dt = solver.stable_time_step()
    first_failure, peak = None, 0.0
    for _ in range(int(duration / dt)):
        solver.step(a, b, dt)
        a, b = b, a
        u, v = a.particle_displacement.numpy(), a.particle_velocity.numpy()
        u[ends, 0] = rate * a.time * (X[ends, 0] - xc)
        v[ends, 0] = v0[ends, 0]
        a.particle_displacement.assign(u)
        a.particle_velocity.assign(v)
        if first_failure is None and a.particle_damage.numpy().any():
            first_failure = rate * a.time * MAT.youngs_modulus / MAT.uniaxial_tensile_strength
        if first_failure is None:
            peak = max(peak, float(np.linalg.eigvalsh(a.particle_stress.numpy().astype(np.float64)).max()))
    x = X + a.particle_displacement.numpy()
    off, idx = model.neighbour_offsets.numpy(), model.neighbour_indices.numpy()
    owner = np.repeat(np.arange(model.particle_count), np.diff(off))
    closest = float(np.linalg.norm(x[owner] - x[idx[: off[-1]]], axis=1).min())
    middle = np.abs(X[:, 0] - xc) < 0.25 * length
    sxx = a.particle_stress.numpy()[middle, 0, 0].astype(np.float64)
    return {
        "first_failure": first_failure,
        "damaged": int(np.count_nonzero(a.particle_damage.numpy())),
        "closest": closest / dx,
        "peak": peak / MAT.uniaxial_tensile_strength,
        "sxx_mean": sxx.mean() / MAT.uniaxial_tensile_strength,
        "sxx_spread": np.ptp(sxx) / MAT.uniaxial_tensile_strength,
        "strain": target * MAT.uniaxial_tensile_strength / MAT.youngs_modulus,
    }


def test_bar_in_tension_neither_clumps_nor_breaks_below_the_tensile_strength():
    """sigma_t = (sigma_c / 2)(sqrt(m^2 + 4 s) - m) = 6.87 MPa. Stretched to 0.85 sigma_t: no
    particle fails, the middle stress is uniform (spread < 5% of sigma_t) and at the nominal
    value, and no pair comes closer than the lateral contraction allows (no tensile clumping:
    closest pair >= dx (1 - 10 strain)). Stretched on to 1.1 sigma_t: the first particle
    fails only once the nominal stress is above 0.9 sigma_t (measured 0.946; the difference is
    the stress concentration 2 dx from the loaded end, where it fails at 0.999 sigma_t)."""
    assert MAT.uniaxial_tensile_strength == pytest.approx(6.87e6, rel=1e-3)
    below = stretched_bar(0.85)
    above = stretched_bar(1.1)
    print(
        f"to 0.85 sigma_t: damaged {below['damaged']}, middle sxx {below['sxx_mean']:.3f} sigma_t (spread "
        f"{below['sxx_spread']:.3f}), peak principal {below['peak']:.3f} sigma_t, "
        f"closest pair {below['closest']:.6f} dx; to 1.1 sigma_t: first failure at nominal "
        f"{above['first_failure']:.3f} sigma_t, peak before it {above['peak']:.3f}"
    )
    assert below["damaged"] == 0 and below["first_failure"] is None
    assert abs(below["sxx_mean"] - 0.85) < 0.05 and below["sxx_spread"] < 0.05
    assert below["peak"] < 1.0
    assert below["closest"] > 1.0 - 10.0 * below["strain"]
    assert above["first_failure"] is not None and above["first_failure"] > 0.9
    assert above["peak"] > 0.97  # it fails where its own stress reached the strength


def test_spinning_cube_stays_stress_free_to_round_off():
    """A 3 x 3 x 3 cube spun at 400 rad/s about a skew axis through 90 degrees (24,000 steps).

    The stress kernel forms the pair sum grad u and the Green-Lagrange strain in float64, so
    the rotation itself adds nothing; what remains is the float32 storage of u (rounded to
    eps32 |u| / 2 per particle, differenced over ~dx: a strain ~ eps32 |u|_max / dx, times the
    P-wave modulus 1.24 E and ~2 for the corrected pair sum, so 4 eps32 E |u|_max / dx covers
    it) plus the real centripetal stress that keeps the particles on their circles,
    rho omega^2 R^2, up to 3x that with the breathing of a body spun up without prestress.
    Measured: 5.5e-7 E against the bound 1.6e-6 E. A non-objective strain would give ~E."""
    dx, omega, angle = 2.0e-3, 400.0, 0.5 * math.pi
    model, solver = block((3 * dx,) * 3, dx, "cpu")
    X = reference_positions(model)
    r = X - X.mean(axis=0)
    axis = np.array([0.3, 0.5, 1.0]) / np.linalg.norm([0.3, 0.5, 1.0])
    a, b = model.state(), model.state()
    a.particle_velocity.assign(np.cross(omega * axis, r).astype(np.float32))
    solver.update_forces(a)
    k0 = total_energy(model, a)[0]
    dt = solver.stable_time_step()
    steps = int(angle / omega / dt)
    peak_stress, peak_u = 0.0, 0.0
    for k in range(steps):
        solver.step(a, b, dt)
        a, b = b, a
        if k % 200 == 199 or k == steps - 1:
            peak_stress = max(peak_stress, float(np.abs(a.particle_stress.numpy()).max()))
            peak_u = max(peak_u, float(np.abs(a.particle_displacement.numpy()).max()))
    E = MAT.youngs_modulus
    centripetal = MAT.density * omega**2 * float(np.max(np.sum(r * r, axis=1)))
    bound = 3.0 * centripetal + 4.0 * EPS32 * E * peak_u / dx
    x = X + a.particle_displacement.numpy()
    U, _, Vt = np.linalg.svd(r.T @ (x - x.mean(axis=0)))  # best-fit rotation (Kabsch)
    turned = math.degrees(math.acos(np.clip((np.trace(Vt.T @ U.T) - 1.0) / 2.0, -1.0, 1.0)))
    kinetic = total_energy(model, a)[0]
    print(
        f"spun {turned:.1f} deg in {steps} steps: peak stress {peak_stress / E:.2e} E, bound {bound / E:.2e} E "
        f"(centripetal {centripetal / E:.1e} E, round-off {4 * EPS32 * peak_u / dx:.1e} E), "
        f"kinetic energy {kinetic / k0 - 1:+.1e}"
    )
    assert 80.0 < turned < 100.0
    assert peak_stress < bound
    assert abs(kinetic / k0 - 1.0) < 1e-3  # the spin keeps its energy: no stress does work on it


def test_isolated_clusters_at_corners_and_edges_stay_finite():
    """Extends test_damage.py's random emptied neighbourhoods with deterministic ones at the
    corners and edges of a 6^3 block: everything released except a pair at a corner (each
    particle has 1 intact neighbour), a line of three along an edge (2 each) and a corner
    tetrahedron (3 each), strained and shaken, 3000 steps with contact on: finite throughout,
    energy never above its start (no runaway), speeds at the scale of the shaking."""
    dx = 2.0e-3
    model, solver = block((6 * dx,) * 3, dx, "cpu", damage=True, damage_law="particle")
    X = reference_positions(model)
    ijk = np.rint(X / dx - 0.5).astype(int)
    clusters = {
        1: [(0, 0, 0), (1, 0, 0)],
        2: [(5, 0, 0), (5, 1, 0), (5, 2, 0)],
        3: [(5, 5, 5), (4, 5, 5), (5, 4, 5), (5, 5, 4)],
        0: [(0, 5, 5)],
    }
    member = {tuple(c): k for k, cells in clusters.items() for c in cells}
    intact = np.array([tuple(c) in member for c in ijk])
    state, other = model.state(), model.state()
    state.particle_damage.assign(np.where(intact, 0, 1).astype(np.int32))
    state.particle_damage_time.assign(np.where(intact, -1.0, -1.0e-3).astype(np.float32))  # released long ago
    rng = np.random.default_rng(7)
    u = np.where(intact[:, None], rng.normal(0.0, 2e-6, X.shape), 0.0)
    v = np.where(intact[:, None], rng.normal(0.0, 1.0, X.shape), 0.0)
    set_displacement(state, u)
    state.particle_velocity.assign(v.astype(np.float32))
    solver.update_forces(state)
    off, idx = model.neighbour_offsets.numpy(), model.neighbour_indices.numpy()
    cut = solver.pair_broken.numpy()[: off[-1]] != 0 if hasattr(solver, "pair_broken") else np.zeros(off[-1], bool)
    bonded = np.array(
        [np.count_nonzero(intact[idx[off[i] : off[i + 1]]] & ~cut[off[i] : off[i + 1]]) for i in range(len(X))]
    )
    for i in np.flatnonzero(intact):
        assert bonded[i] == member[tuple(ijk[i])], (ijk[i], bonded[i])
    e0 = sum(total_energy(model, state))
    dt = solver.stable_time_step()
    worst_energy, worst_speed = 0.0, 0.0
    for k in range(3000):
        solver.step(state, other, dt)
        state, other = other, state
        if k % 100 == 99:
            for name in ("particle_stress", "particle_force", "particle_velocity", "particle_displacement"):
                assert np.isfinite(getattr(state, name).numpy()).all(), (name, k)
            worst_energy = max(worst_energy, sum(total_energy(model, state)) / e0)
            worst_speed = max(worst_speed, float(np.abs(state.particle_velocity.numpy()).max()))
    print(f"isolated clusters: energy at most {worst_energy:.3f} of the start, fastest component {worst_speed:.2f} m/s")
    assert worst_energy < 1.05
    assert worst_speed < 10.0  # started from 1 m/s components and 2 um noise (c_p * 1e-3 = 3.7 m/s)


def test_free_vibration_100k_steps_energy_bounded_no_zero_energy_growth():
    """First axial mode of a 12 x 6 x 6 mm free bar (54 particles), no viscosity, 100,000 steps
    (about 2000 periods). Velocity Verlet is symplectic: the energy oscillates without drift;
    the share held by the hourglass penalty (not in the strain energy) makes it dip by ~2%.
    Bounded: within [0.95, 1.01] of the start throughout (measured 0.983 .. 0.998). Zero-energy
    modes: the roughness indicator of test_waves.py in the last tenth of the run stays within
    1.5x its first-tenth maximum (measured 1.97e-7 vs 1.66e-7 m)."""
    dx, length = 2.0e-3, 0.012
    model, solver = block((length, 0.006, 0.006), dx, "cpu", viscosity_alpha=0.0)
    X = reference_positions(model)
    u = np.zeros_like(X)
    u[:, 0] = 2.0e-7 * np.cos(math.pi * (X[:, 0] - X[:, 0].min() + 0.5 * dx) / length)
    a, b = model.state(), model.state()
    set_displacement(a, u)
    solver.update_forces(a)
    e0 = sum(total_energy(model, a))
    dt = solver.stable_time_step()
    energy, rough = [], []
    for k in range(100_000):
        solver.step(a, b, dt)
        a, b = b, a
        if k % 250 == 249:
            energy.append(sum(total_energy(model, a)) / e0)
            rough.append(roughness(model, a.particle_displacement.numpy().astype(np.float64)))
    energy, rough = np.array(energy), np.array(rough)
    tenth = len(rough) // 10
    print(
        f"100k steps: energy {energy.min():.4f} .. {energy.max():.4f} of the start; roughness first tenth "
        f"{rough[:tenth].max():.3e} m, last tenth {rough[-tenth:].max():.3e} m"
    )
    assert 0.95 < energy.min() and energy.max() < 1.01
    assert rough[-tenth:].max() < 1.5 * rough[:tenth].max()
    assert np.isfinite(a.particle_stress.numpy()).all()


class Cube(Scene):
    """A free 12 mm cube with damage and contact (tests only, not registered)."""

    name = "test-cube"
    record_interval = 2.0e-6

    def __init__(self, steps: int):
        super().__init__({})
        self.steps = steps

    @property
    def duration(self):
        return self.steps * 0.3 * 2.0e-3 / MAT.p_wave_speed

    def build(self, device):
        b = ModelBuilder(MAT, 2.0e-3)
        b.add_particles(cuboid((0.012, 0.012, 0.012), 2.0e-3))
        # the chips are released by hand, which is the particle law's meaning of a failure
        return b.finalize(device), {"damage": True, "damage_law": "particle"}


def fragments_run(fly: bool, steps: int = 2000):
    run = Run(Cube(steps), None, quiet=True, domain_padding=5.0)
    X = run.model.reference_positions_host.astype(np.float64)
    n = run.model.particle_count
    chips = np.argsort(X[:, 0] + X[:, 1])[:4]  # the four nearest the (-x, -y) edge
    directions = np.array([[-1, -1, 0], [-1, 0.2, 0.1], [0.3, -1, -0.2], [-0.5, -0.5, -0.7]])
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    damage = np.zeros(n, np.int32)
    damage[chips] = 1
    failed = np.full(n, -1.0, np.float32)
    failed[chips] = -1.0e-3  # released long ago: free fragments
    u, v = np.zeros((n, 3), np.float32), np.zeros((n, 3), np.float32)
    if fly:  # 50 dx out already, 2000 m/s further out
        u[chips] = 0.10 * directions
        v[chips] = 2000.0 * directions
    run.state.particle_damage.assign(damage)
    run.state.particle_damage_time.assign(failed)
    run.state.particle_displacement.assign(u)
    run.state.particle_velocity.assign(v)
    t0 = time.perf_counter()
    summary = run.execute()
    return run, summary, chips, (time.perf_counter() - t0) / steps


def test_fragments_flying_far_neither_crash_nor_stop_the_run():
    """Four released particles shot off at 2000 m/s from 50 dx out, into negative coordinates,
    end ~0.75 m away: over three spans of the 128^3 contact hash grid (cell 0.8 dx), so they
    alias onto the specimen's cells. The run completes, every state is finite, the chips fly exactly
    ballistic (aliased candidates are filtered by distance: no force reaches them) and the
    intact cube stays intact. Step costs with and without the chips are printed, not asserted."""
    run, summary, chips, cost = fragments_run(True)
    _, reference, _, cost_at_rest = fragments_run(False)
    assert summary["status"] == "completed" and reference["status"] == "completed"
    x = run.model.reference_positions_host + run.state.particle_displacement.numpy()
    grid_span = 128 * run.model.contact_distance
    distance = np.linalg.norm(x[chips] - x.mean(axis=0), axis=1)
    assert distance.min() > 3.0 * grid_span
    speed = np.linalg.norm(run.state.particle_velocity.numpy()[chips], axis=1)
    np.testing.assert_allclose(speed, 2000.0, rtol=1e-6)
    rest = np.setdiff1d(np.arange(run.model.particle_count), chips)
    assert not run.state.particle_damage.numpy()[rest].any()
    assert np.isfinite(run.state.particle_stress.numpy()).all()
    print(
        f"chips at {distance.min():.2f} .. {distance.max():.2f} m ({distance.min() / grid_span:.1f} grid spans); "
        f"step cost {cost * 1e6:.0f} us with the chips far away, {cost_at_rest * 1e6:.0f} us with them at rest"
    )


# ---------------------------------------------------------------------------- checkpoint and restart


def test_sigterm_then_resume_gives_identical_outputs(tmp_path):
    """A subprocess run killed with SIGTERM mid-way checkpoints and exits 143; `--resume`
    finishes it. history.csv, frames.pvd, the final state (final checkpoint) and the summary
    (but wall times) equal those of a run never stopped, bit for bit. While the run goes,
    history.csv and frames.pvd parse at every poll (nothing half-written is ever visible)."""
    args = [
        "ucs",
        "--set",
        "dx=0.005",
        "--set",
        "speed=1",
        "--frame-every",
        "2e-5",
        "--checkpoint-every",
        "1e-5",
        "--quiet",
    ]
    env = subprocess_env()
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    subprocess.run(
        [sys.executable, "-m", "gpdwarp", "run", *args, "--out", str(whole)], check=True, env=env, timeout=300
    )
    proc = subprocess.Popen([sys.executable, "-m", "gpdwarp", "run", *args, "--out", str(cut)], env=env)
    polls, deadline = 0, time.time() + 240
    while time.time() < deadline:
        try:
            text = (cut / "history.csv").read_text()
        except OSError:
            text = ""
        if text:
            # whole rows only; a line being written at this instant (after its page boundary) is not yet a row
            lines = text.splitlines()[: text.count("\n")]
            assert len({len(line.split(",")) for line in lines}) == 1
            assert len(read_history(cut / "history.csv")) >= len(lines) - 2
            if (cut / "frames.pvd").exists():
                ET.parse(cut / "frames.pvd")
            polls += 1
            if len(lines) > 200:
                break
        assert proc.poll() is None, "the run ended before it could be interrupted"
        time.sleep(0.01)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=120) == 128 + signal.SIGTERM
    interrupted = json.loads((cut / "summary.json").read_text())
    assert interrupted["status"] == "interrupted" and interrupted["signal"] == "SIGTERM"
    stopped_at = interrupted["step"]
    code = subprocess.run(
        [sys.executable, "-m", "gpdwarp", "run", "--resume", str(cut), "--quiet"], check=False, env=env, timeout=300
    ).returncode
    assert code == 0
    a, b = (whole / "history.csv").read_text(), (cut / "history.csv").read_text()
    rows_after = [r for r in read_history(cut / "history.csv") if r["step"] > stopped_at]
    assert rows_after and a == b
    assert (whole / "frames.pvd").read_text() == (cut / "frames.pvd").read_text()
    ma, xa = ckpt.read_checkpoint(whole / ckpt.CHECKPOINT_NAME)
    mb, xb = ckpt.read_checkpoint(cut / ckpt.CHECKPOINT_NAME)
    assert ma["status"] == mb["status"] == "completed" and ma["step"] == mb["step"]
    assert set(xa) == set(xb) and all(np.array_equal(xa[k], xb[k]) for k in xa), [
        k for k in xa if not np.array_equal(xa[k], xb[k])
    ]
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (whole, cut))
    timing = {"wall_seconds", "particle_steps_per_second", "resumes"}
    assert {k: v for k, v in sa.items() if k not in timing} == {k: v for k, v in sb.items() if k not in timing}
    assert sb["resumes"][0]["step"] == stopped_at
    print(
        f"interrupted at step {stopped_at} of {ma['step']} after {polls} clean polls; "
        f"{len(rows_after)} rows after it equal"
    )


def interrupted_at(out: Path, step: int, params: dict) -> None:
    run = Run(UCS(params), out, quiet=True, frame_interval=1e-4)
    original = run.solver.step

    def stop(a, b, dt):
        original(a, b, dt)
        if b.step == step:
            run._signal = signal.SIGTERM  # what the handler does on a real signal

    run.solver.step = stop
    with pytest.raises(RunInterrupted):
        run.execute()


@pytest.mark.parametrize("law, loading", [("particle", {}), ("fault", {}), ("phasefield", {}),
                                          ("particle", {"loading": "shpb", "speed": 20.0})])
def test_resume_is_bit_identical_around_the_onset_of_damage(tmp_path, law, loading):
    """Restart points before damage, between the first failure and the contact check that
    switches particle contact on (CONTACT_CHECK_INTERVAL), and after: every state array,
    solver array (correction matrices, cut pairs, damage counter; under the fault law its crack
    planes, slips, damage and releases) and history row equal.

    With solver.reset_caches() alone, instead of the saved solver arrays, the correction
    matrices come back the same, but the damage counter restarts at 0, contact switches on
    up to 19 steps early and the cut pairs are rebuilt from the final damage only: that is
    why the checkpoint carries the solver's arrays (printed here, not asserted). Between split
    Hopkinson bars the bar ends' travel and speed are State arrays and resume with it."""
    params = {**TINY_UCS, "speed": 4.0, "damage_law": law, **loading}
    whole = Run(UCS(params), tmp_path / "whole", quiet=True, frame_interval=1e-4)
    whole.execute()
    first = min(int(r["step"]) for r in whole.history if r["damaged_fraction"] > 0)
    _, reference = ckpt.read_checkpoint(tmp_path / "whole" / ckpt.CHECKPOINT_NAME)
    text = (tmp_path / "whole" / "history.csv").read_text()
    for k, recompute_only in ((first - 3, False), (first + 1, False), (first + 25, False), (first + 25, True)):
        out = tmp_path / f"k{k}-{recompute_only}"
        interrupted_at(out, k, params)
        run = Run.resume(out, quiet=True, recompute_only=recompute_only)
        run.execute()
        _, arrays = ckpt.read_checkpoint(out / ckpt.CHECKPOINT_NAME)
        differ = sorted(key for key in reference if not np.array_equal(reference[key], arrays[key]))
        same_history = (out / "history.csv").read_text() == text
        if recompute_only:
            print(
                f"restart at step {k} (first failure {first}) with reset_caches only: history identical "
                f"{same_history}, arrays that differ at the end: {differ}"
            )
        else:
            assert differ == [] and same_history, (k, differ)


# each scene at a tiny size and a short time (a few hundred steps)
RESUMED_SCENES = {
    "ucs": {**TINY_UCS, "speed": 4.0},
    "brazilian": {"dx": 5.0e-3, "speed": 3.0, "time_cap": 60.0e-6},
    "nscb": {"dx": 5.0e-3, "time_cap": 40.0e-6},
    "triaxial": {"dx": 5.0e-3, "diameter": 0.025, "height": 0.05, "confining_pressure": 10.0e6, "speed": 5.0,
                 "strain_cap": 2.0e-3},
    "ucs-elastic": {"dx": 5.0e-3, "strain_end": 1.0e-4},
}


@pytest.mark.parametrize("name", sorted(RESUMED_SCENES))
def test_every_scene_resumes_from_its_checkpoint_to_the_same_figures(name, tmp_path):
    """Every scene's run stopped at a periodic checkpoint (the one before the last, as a run killed there leaves
    it) resumes through Run.resume to the uninterrupted run's summary, every figure but the wall clock's equal:
    what the checkpoint holds of the scene's probes comes back. (The Brazilian disc's probe holds its
    Placement, a frozen dataclass that the restore once tried to assign into: resuming it raised
    FrozenInstanceError.)"""
    from gpdwarp.scenarios import get_scene

    params = RESUMED_SCENES[name]
    whole = tmp_path / "whole"
    expected = Run(get_scene(name)(params), whole, quiet=True, checkpoint_interval=10.0e-6).execute()
    cut = tmp_path / "cut"
    cut.mkdir()
    for f in ("config.json", "history.csv", "events.json"):
        if (whole / f).exists():
            (cut / f).write_bytes((whole / f).read_bytes())
    (cut / ckpt.CHECKPOINT_NAME).write_bytes((whole / ckpt.PREVIOUS_NAME).read_bytes())
    (cut / "summary.json").write_text('{"status": "interrupted"}\n')
    resumed = Run.resume(cut, quiet=True).execute()
    timing = {"wall_seconds", "particle_steps_per_second", "resumes"}
    differ = sorted(k for k in expected if k not in timing and json.dumps(expected[k], default=float)
                    != json.dumps(resumed.get(k), default=float))
    assert resumed["resumes"] and not differ, differ


def test_sigint_checkpoints_after_the_step_and_exits_130(tmp_path):
    """A real SIGINT (Ctrl-C) to this process at step 30: the handler lets the step finish,
    the run checkpoints at step 30, marks summary.json interrupted and raises RunInterrupted
    (exit code 130); pytest's own handler is back afterwards; --resume finishes the run."""
    import os

    before = signal.getsignal(signal.SIGINT)
    out = tmp_path / "run"
    run = Run(UCS({**TINY_UCS, "speed": 4.0}), out, quiet=True, frame_interval=1e-4)
    inject(run, 30, lambda state: os.kill(os.getpid(), signal.SIGINT))
    with pytest.raises(RunInterrupted) as info:
        run.execute()
    assert info.value.exit_code == 130 and "interrupted by SIGINT at step 30" in str(info.value)
    assert signal.getsignal(signal.SIGINT) is before
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["step"] == 30
    meta, _ = ckpt.read_checkpoint(out / ckpt.CHECKPOINT_NAME)
    assert meta["step"] == 30 and meta["resumable"]
    code, _, err = cli("run", "--resume", out, "--quiet")
    assert code == 0, err
    assert json.loads((out / "summary.json").read_text())["status"] == "completed"


def test_checkpoint_files_are_atomic_keep_the_previous_and_hold_no_pickle(tmp_path):
    out = tmp_path / "run"
    run = Run(UCS({**TINY_UCS, "speed": 4.0}), out, quiet=True, frame_interval=1e-4, checkpoint_interval=4e-6)
    run.execute()
    newest, previous = out / ckpt.CHECKPOINT_NAME, out / ckpt.PREVIOUS_NAME
    m1, _ = ckpt.read_checkpoint(newest)
    m0, _ = ckpt.read_checkpoint(previous)
    assert m1["status"] == "completed" and m0["status"] == "running" and m0["step"] < m1["step"]
    assert not list(out.glob("*.tmp"))
    with np.load(newest, allow_pickle=False) as data:  # loads as plain arrays: nothing pickled
        assert all(data[k].dtype != object for k in data.files)
    # a damaged newest checkpoint: the previous one is used
    newest.write_bytes(newest.read_bytes()[:1000])
    path, meta, _ = ckpt.latest_checkpoint(out)
    assert path == previous and meta["step"] == m0["step"]
    # scene probe state goes through the snapshot as plain data and comes back in place
    arrays: dict = {}
    tree = ckpt.snapshot(run.scene, arrays)
    json.dumps(tree)
    assert tree["fracture"]["__object__"]["_next"] == run.scene.fracture._next
    probe = run.scene.probe
    other = UCS({**TINY_UCS, "speed": 4.0})
    other.build("cpu")
    top = other.probe.top
    ckpt.restore(other, tree, arrays)
    assert other.probe.top is top and other.fracture.last["count"] == run.scene.fracture.last["count"]
    np.testing.assert_array_equal(other.fracture.last["labels"], run.scene.fracture.last["labels"])
    assert sorted(other.probe.layers) == sorted(probe.layers)


def test_resume_refusals(tmp_path):
    out = tmp_path / "run"
    Run(UCS({**TINY_UCS, "speed": 4.0}), out, quiet=True, frame_interval=1e-4).execute()
    assert_clear_refusal(*cli("run", "--resume", out)[::2], "the run is complete")
    assert_clear_refusal(*cli("run", "--resume", tmp_path / "nothing")[::2], "is not a directory")
    assert_clear_refusal(*cli("run", "--resume", out, "--set", "speed=3")[::2], "--set cannot be combined")
    assert_clear_refusal(*cli("run")[::2], "a scene name is needed")
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "config.json").write_text((out / "config.json").read_text())
    assert_clear_refusal(*cli("run", "--resume", tmp_path / "empty")[::2], "no checkpoint to resume from")
    # a run written when a setting of the law resolved otherwise (a default changed since: the fault law's
    # release became the crack band on 2026-12-24) is refused, naming the setting, and left as it was
    stopped = tmp_path / "stopped"
    interrupted_at(stopped, 5, {**TINY_UCS, "speed": 4.0})
    config = json.loads((stopped / "config.json").read_text())
    config["solver"]["release"] = "linear"
    (stopped / "config.json").write_text(json.dumps(config))
    before = sorted((p.name, p.stat().st_mtime_ns) for p in stopped.rglob("*"))
    assert_clear_refusal(*cli("run", "--resume", stopped)[::2], "release = 'linear' then, 'band' now")
    assert sorted((p.name, p.stat().st_mtime_ns) for p in stopped.rglob("*")) == before


def test_guard_domain_is_generous():
    """The domain extends 10 specimen sizes beyond the specimen: fragments are not 'lost' early."""
    model, _ = block((0.010, 0.012, 0.004), 2.0e-3, "cpu")
    guard = Guard(model)
    lo, hi = guard.domain
    assert np.all(hi - lo > 20 * 0.012)
