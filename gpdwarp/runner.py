"""The run loop: scene -> model -> solver steps -> recorders -> run directory.

Every record the state is copied to the host anyway; there the guards check it (finite
values, speeds, the domain, the rigid planes and cylinders, the energy balance) off the
per-step path. Checkpoints are written every `checkpoint_interval` of simulated time, on
SIGINT / SIGTERM and at the end; `Run.resume(run_dir)` continues from the newest one, bit
for bit on the same device. See docs/robustness.md.
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import signal
import sys
import threading
import time as wallclock
from pathlib import Path

import numpy as np
import warp as wp

from gpdwarp import checkpoint as ckpt
from gpdwarp.measure import EnergyLedger, energies
from gpdwarp.params import ParameterError, check_material
from gpdwarp.recorders import FrameRecorder, HistoryRecorder, write_json_atomic
from gpdwarp.scene import Scene
from gpdwarp.solver import CFL_FACTOR, GPDSolver

# The domain: the specimen's bounding box grown on every side by this many times its largest
# dimension. Fragments of a rock specimen do not fly that far within a run; a particle that
# does has been shot off by an instability.
DOMAIN_PADDING_FACTOR = 10.0
# A particle faster than the P-wave speed moves more than 0.3 dx per step (dt = 0.3 dx / c_p):
# contact, which acts within 0.8 dx, can no longer catch it. No rock fragment is that fast.
SPEED_LIMIT_FACTOR = 1.0
# The run stops when the tracked energy exceeds what was put in by more than this fraction of
# it plus ENERGY_FLOOR_FACTOR M c_p^2 (the energy of a uniform strain of 4.5e-5 in the whole
# specimen, far above round-off): an instability grows energy exponentially, so it is caught
# within a few records; the scheme's own imbalance stays within a few 10% (docs/robustness.md).
ENERGY_GUARD_BOUND = 1.0
ENERGY_FLOOR_FACTOR = 1.0e-9
MIN_PARTICLES_ACROSS = 3
# default checkpoint interval: this many per the scene's time cap
CHECKPOINTS_PER_RUN = 20
# the diagnostic VTK of a failure holds at most this many offending particles
DIAGNOSTIC_PARTICLES = 100_000


class SimulationError(RuntimeError):
    """The state became invalid; the message names step, time, field and particle.

    Attributes:
        step, time [s]: where the guard found it; field: the array or check that failed;
        particles: indices of the offending particles (the first is named in the message).
    """

    def __init__(
        self, message: str, step: int | None = None, time: float | None = None, field: str | None = None, particles=()
    ):
        super().__init__(message)
        self.step, self.time, self.field = step, time, field
        self.particles = np.asarray(particles, dtype=np.int64).ravel()

    def as_dict(self) -> dict:
        return {
            "step": self.step,
            "time": self.time,
            "field": self.field,
            "particle": int(self.particles[0]) if self.particles.size else None,
            "particle_count": int(self.particles.size),
        }


class RunInterrupted(RuntimeError):
    """SIGINT or SIGTERM stopped the run after a checkpoint; exit_code = 128 + signal number."""

    def __init__(self, message: str, signum: int):
        super().__init__(message)
        self.signum = signum
        self.exit_code = 128 + signum


def versions() -> dict:
    import gpdwarp

    return {
        "gpdwarp": gpdwarp.__version__,
        "warp": wp.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "platform": platform.platform(),
    }


def check_run_dir(out: Path, force: bool) -> Path:
    """ParameterError unless `out` may become a run directory; changes nothing on disk."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ParameterError(f"--out '{out}' exists and is not a directory")
    if out.is_dir() and any(out.iterdir()):
        if not force:
            raise ParameterError(
                f"run directory '{out}' exists and is not empty; choose another --out or pass --force to replace it"
            )
        if not (out / "config.json").is_file():
            raise ParameterError(
                f"'{out}' is not empty and holds no config.json: it is not a gpdwarp run directory, "
                "and --force replaces only those; choose another --out"
            )
    return out


def prepare_run_dir(out: Path, force: bool) -> Path:
    out = check_run_dir(out, force)
    if out.is_dir() and any(out.iterdir()):
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    return out


def check_resolution(model) -> None:
    """At least MIN_PARTICLES_ACROSS particle layers along every axis of the model."""
    X = model.reference_positions_host.astype(np.float64)
    layers = [np.unique(np.floor((X[:, a] - X[:, a].min()) / model.dx + 0.5)).size for a in range(3)]
    if min(layers) < MIN_PARTICLES_ACROSS:
        axis = "xyz"[int(np.argmin(layers))]
        raise ParameterError(
            f"parameter 'dx' = {model.dx!r} leaves {min(layers)} particle layer(s) across the model along "
            f"{axis}; accepted is a dx giving at least {MIN_PARTICLES_ACROSS} across the thinnest dimension"
        )


class Guard:
    """Cheap checks of a host copy of the state: finite values, speeds, domain, rigid bodies, energy."""

    def __init__(self, model, domain_padding: float | None = None):
        self.model = model
        X = model.reference_positions_host.astype(np.float64)
        self.reference = X
        lo, hi = X.min(axis=0) - 0.5 * model.dx, X.max(axis=0) + 0.5 * model.dx
        pad = DOMAIN_PADDING_FACTOR * float(np.max(hi - lo)) if domain_padding is None else float(domain_padding)
        self.domain_padding = pad
        self.domain = (lo - pad, hi + pad)
        self.max_speed = SPEED_LIMIT_FACTOR * model.material.p_wave_speed
        total_mass = float(np.sum(model.particle_mass_host))
        self.energy_floor = ENERGY_FLOOR_FACTOR * total_mass * model.material.p_wave_speed**2

    def check(self, host: dict, step: int, time: float) -> dict:
        """Raise SimulationError on the first failed check; return the figures (max_speed, max_rigid_overlap)."""
        where = f"at step {step}, time {time:.6e} s"
        for name, a in host.items():
            if a.dtype.kind != "f" or np.isfinite(a).all():
                continue
            idx = np.flatnonzero(~np.isfinite(a.reshape(a.shape[0], -1)).all(axis=1))
            raise SimulationError(
                f"non-finite {name} {where}, particle {idx[0]} ({idx.size} particles)", step, time, name, idx
            )
        v = host["particle_velocity"]
        speed2 = np.einsum("ij,ij->i", v, v)
        if speed2.max(initial=0.0) > self.max_speed**2:
            idx = np.flatnonzero(speed2 > self.max_speed**2)
            raise SimulationError(
                f"runaway particle_velocity {where}, particle {idx[0]}: {np.sqrt(speed2[idx[0]]):.4g} m/s exceeds "
                f"the P-wave speed {self.max_speed:.4g} m/s ({idx.size} particles)",
                step,
                time,
                "particle_velocity",
                idx,
            )
        x = self.reference + host["particle_displacement"].astype(np.float64)
        lo, hi = self.domain
        outside = np.any((x < lo) | (x > hi), axis=1)
        if outside.any():
            idx = np.flatnonzero(outside)
            raise SimulationError(
                f"particle {idx[0]} left the domain {where}: position {np.array2string(x[idx[0]], precision=4)} m "
                f"is outside [{np.array2string(lo, precision=4)}, {np.array2string(hi, precision=4)}] m "
                f"({idx.size} particles)",
                step,
                time,
                "particle_displacement",
                idx,
            )
        return {
            "max_speed": float(np.sqrt(speed2.max(initial=0.0))),
            "max_rigid_overlap": self._rigid_bodies(x, where, step, time),
        }

    def _rigid_bodies(self, x: np.ndarray, where: str, step: int, time: float) -> float:
        """Largest overlap [m] of a particle (radius r) with a plane or cylinder; a centre more than r inside fails."""
        m = self.model
        r = m.particle_radius
        worst = 0.0
        for plane in m.planes:
            n = np.asarray(plane.normal, float)
            distance = (x - plane.position(time)) @ n
            passed = distance < -r
            if passed.any():
                idx = np.flatnonzero(passed)
                raise SimulationError(
                    f"particle {idx[0]} passed through plane '{plane.name}' {where}: its centre is "
                    f"{-distance[idx[0]] * 1e3:.4g} mm behind the plane, more than its radius "
                    f"{r * 1e3:.4g} mm ({idx.size} particles)",
                    step,
                    time,
                    f"plane {plane.name}",
                    idx,
                )
            worst = max(worst, float(np.max(r - distance, initial=0.0)))
        for cyl in getattr(m, "cylinders", []):
            a = np.asarray(cyl.axis, float)
            rel = x - cyl.position(time)
            radial = rel - np.outer(rel @ a, a)
            distance = np.sqrt(np.einsum("ij,ij->i", radial, radial)) - cyl.radius
            passed = distance < -r
            if passed.any():
                idx = np.flatnonzero(passed)
                raise SimulationError(
                    f"particle {idx[0]} passed into cylinder '{cyl.name}' {where}: its centre is "
                    f"{-distance[idx[0]] * 1e3:.4g} mm inside the surface, more than its radius "
                    f"{r * 1e3:.4g} mm ({idx.size} particles)",
                    step,
                    time,
                    f"cylinder {cyl.name}",
                    idx,
                )
            worst = max(worst, float(np.max(r - distance, initial=0.0)))
        return worst

    def check_energy(self, excess: float, supplied: float, host: dict, step: int, time: float) -> None:
        """SimulationError if the tracked energy exceeds the `supplied` [J] by `excess` [J] beyond the bound."""
        if excess > ENERGY_GUARD_BOUND * max(supplied, 0.0) + self.energy_floor:
            v = host["particle_velocity"].astype(np.float64)
            kinetic = self.model.particle_mass_host * np.einsum("ij,ij->i", v, v)
            idx = np.argsort(-kinetic)[: max(1, int(np.count_nonzero(kinetic > 0.01 * kinetic.max())))]
            raise SimulationError(
                f"energy balance broken at step {step}, time {time:.6e} s: the tracked energy exceeds the "
                f"{supplied:.4g} J put in by {excess:.4g} J (accepted: up to {ENERGY_GUARD_BOUND:g} times "
                f"it plus {self.energy_floor:.3g} J); particle {idx[0]} has the largest kinetic energy",
                step,
                time,
                "energy_balance_error",
                idx,
            )


class Run:
    """One simulation of a scene, recording into `out` (None: record nothing, for tests and benchmarks).

    Args:
        dt: time step [s], at most the stable one (default: the stable one).
        frame_interval: simulated time [s] between VTK frames (default: the scene's).
        checkpoint_interval: simulated time [s] between checkpoints; 0 for none but the last
            (default: the scene's time cap / CHECKPOINTS_PER_RUN).
        domain_padding: margin [m] around the specimen's box beyond which a particle is lost
            (default DOMAIN_PADDING_FACTOR times its largest dimension).
    """

    def __init__(
        self,
        scene: Scene,
        out: Path | None = None,
        device=None,
        dt: float | None = None,
        frame_interval: float | None = None,
        force: bool = False,
        quiet: bool = False,
        checkpoint_interval: float | None = None,
        domain_padding: float | None = None,
        _existing_dir=None,
    ):
        self.scene = scene
        self.device = wp.get_device(device)
        self.quiet = quiet
        with wp.ScopedDevice(self.device):
            self.model, solver_options = scene.build(self.device)
        check_material(self.model.material)
        check_resolution(self.model)
        self.solver = GPDSolver(self.model, **solver_options)
        stable = self.solver.stable_time_step()
        if dt is not None:
            if not (isinstance(dt, (int, float)) and np.isfinite(dt) and dt > 0.0):
                raise ParameterError(
                    f"--dt = {dt!r} is not accepted: a positive time step [s] up to the stable {stable:.4e} s is"
                )
            if dt > stable * (1.0 + 1e-9):
                raise ParameterError(
                    f"--dt = {dt:.4e} s exceeds the stable time step {stable:.4e} s "
                    f"(CFL factor {CFL_FACTOR} x dx / c_p); accepted is 0 < dt <= {stable:.4e} s"
                )
        self.dt = float(dt if dt is not None else stable)
        self.frame_interval = float(frame_interval if frame_interval is not None else scene.frame_interval)
        if not (np.isfinite(self.frame_interval) and self.frame_interval > 0.0):
            raise ParameterError(f"--frame-every = {self.frame_interval!r} is not accepted: a positive time [s] is")
        if checkpoint_interval is None:
            checkpoint_interval = scene.duration / CHECKPOINTS_PER_RUN
        if not (np.isfinite(checkpoint_interval) and checkpoint_interval >= 0.0):
            raise ParameterError(
                f"--checkpoint-every = {checkpoint_interval!r} is not accepted: a time >= 0 [s] is (0: none)"
            )
        self.checkpoint_interval = float(checkpoint_interval)
        self.guard = Guard(self.model, domain_padding)
        self.ledger = EnergyLedger(self.model, reference_bonded=self.solver.damage_law_code >= 2)
        if _existing_dir is not None:
            self.out = Path(_existing_dir)
        else:
            self.out = prepare_run_dir(out, force) if out is not None else None
        self.state = self.model.state()
        self.state_next = self.model.state()
        self.history: list[dict] = []
        self.wall_seconds = 0.0
        self.resumes: list[dict] = []
        self._resumed = False
        self._next_frame = 0.0
        self._next_checkpoint = self.checkpoint_interval
        self._frame_entries: list = []
        self._last_good = None  # (host, time, step) of the last state the guards passed
        self._signal = None
        self._t0 = None
        self._frames = None

    # ------------------------------------------------------------------ resume

    @classmethod
    def resume(
        cls,
        run_dir: Path,
        device=None,
        quiet: bool = False,
        checkpoint_interval: float | None = None,
        recompute_only: bool = False,
    ) -> Run:
        """The run of `run_dir` at its newest checkpoint, ready to execute() to the end.

        Scene, parameters, dt and frame interval come from its config.json. recompute_only:
        restore the solver with reset_caches alone (tests).
        """
        from gpdwarp.scene import get_scene

        run_dir = Path(run_dir)
        if not run_dir.is_dir():
            raise ParameterError(f"--resume '{run_dir}' is not a directory")
        try:
            config = json.loads((run_dir / "config.json").read_text())
        except (OSError, ValueError) as exc:
            raise ParameterError(f"--resume '{run_dir}': config.json cannot be read ({exc})") from None
        try:
            status = json.loads((run_dir / "summary.json").read_text()).get("status")
        except (OSError, ValueError):
            status = None
        if status == "completed":
            raise ParameterError(f"--resume '{run_dir}': the run is complete; there is nothing to resume")
        path, meta, arrays = ckpt.latest_checkpoint(run_dir)
        if not meta.get("resumable", False):
            raise ParameterError(f"--resume '{run_dir}': {path.name} is not resumable ({meta.get('status')})")
        missing = [k for k in ("scene", "params", "dt") if k not in config]
        if missing:
            raise ParameterError(f"--resume '{run_dir}': config.json lacks {', '.join(missing)}")
        scene = get_scene(config["scene"])(config["params"])
        if checkpoint_interval is None:
            checkpoint_interval = config.get("checkpoint_interval")
        run = cls(
            scene,
            None,
            device=device,
            dt=config["dt"],
            frame_interval=config.get("frame_interval"),
            quiet=quiet,
            checkpoint_interval=checkpoint_interval,
            domain_padding=config.get("domain_padding"),
            _existing_dir=run_dir,
        )
        run._load(path, meta, arrays, recompute_only)
        return run

    def _load(self, path: Path, meta: dict, arrays: dict, recompute_only: bool = False) -> None:
        if meta["model"] != ckpt.model_fingerprint(self.model):
            raise ParameterError(
                f"{path}: the checkpoint belongs to a different model (the scene's code or its "
                "parameters changed since it was written); it cannot be resumed"
            )
        if meta["dt"] != self.dt:
            raise ParameterError(f"{path}: written with dt = {meta['dt']!r} s, not {self.dt!r} s")
        state_arrays = ckpt.split(arrays, "state")
        missing = [k for k in self.state.ARRAY_FIELDS if k not in state_arrays]
        if missing:
            raise ParameterError(
                f"{path}: the checkpoint lacks state arrays {missing} (written by another gpdwarp version)"
            )
        self.state.load_numpy(state_arrays, meta["time"], meta["step"])
        ckpt.restore_solver(self.solver, self.state, ckpt.split(arrays, "solver"), meta["solver_flags"], recompute_only)
        self.ledger.load_state_dict(meta["ledger"], ckpt.split(arrays, "ledger"))
        ckpt.restore(self.scene, meta["scene"], arrays)
        self.history = ckpt.array_to_table(meta["history_columns"], arrays["history"])
        self._frame_entries = [tuple(e) for e in meta["frames"]]
        self._next_frame = meta["next_frame"]
        self._next_checkpoint = meta["next_checkpoint"]
        self.wall_seconds = meta["wall_seconds"]
        self.resumes = list(meta.get("resumes", [])) + [
            {"step": meta["step"], "time": meta["time"], "checkpoint": path.name}
        ]
        self._resumed = True

    # ------------------------------------------------------------------ checkpoints

    def checkpoint_payload(self, host: dict, status: str = "running", resumable: bool = True) -> tuple[dict, dict]:
        arrays = {f"state.{k}": host[k] for k in self.state.ARRAY_FIELDS}
        arrays.update({f"solver.{k}": v for k, v in ckpt.solver_arrays(self.solver).items()})
        ledger_scalars, ledger_arrays = self.ledger.state_dict()
        arrays.update({f"ledger.{k}": v for k, v in ledger_arrays.items()})
        scene_tree = ckpt.snapshot(self.scene, arrays, "scene")
        columns, table = ckpt.table_to_array(self.history)
        arrays["history"] = table
        meta = {
            "status": status,
            "resumable": resumable,
            "scene_name": self.scene.name,
            "params": self.scene.p,
            "step": int(self.state.step),
            "time": float(self.state.time),
            "dt": self.dt,
            "device": str(self.device),
            "model": ckpt.model_fingerprint(self.model),
            "solver_flags": {k: getattr(self.solver, k) for k in ckpt.SOLVER_FLAGS},
            "solver_settings": ckpt.solver_settings(self.solver),
            "ledger": ledger_scalars,
            "scene": scene_tree,
            "history_columns": columns,
            "frames": [list(e) for e in self._frame_entries],
            "next_frame": self._next_frame,
            "next_checkpoint": self._next_checkpoint,
            "wall_seconds": self._wall(),
            "resumes": self.resumes,
            "versions": versions(),
        }
        return meta, arrays

    def write_checkpoint(
        self,
        host: dict | None = None,
        name: str = ckpt.CHECKPOINT_NAME,
        status: str = "running",
        resumable: bool = True,
    ) -> Path | None:
        """Write a checkpoint of the current state (guard-checked first when resumable)."""
        if self.out is None:
            return None
        if host is None:
            host = self.host()
        if resumable:
            self.guard.check(host, self.state.step, self.state.time)
            self._last_good = (host, self.state.time, self.state.step)
        meta, arrays = self.checkpoint_payload(host, status, resumable)
        return ckpt.write_checkpoint(self.out / name, meta, arrays, keep_previous=(name == ckpt.CHECKPOINT_NAME))

    # ------------------------------------------------------------------ the loop

    def banner(self) -> str:
        m = self.model
        return (
            f"gpdwarp {self.scene.name}: {m.particle_count} particles, "
            f"{m.neighbours_per_particle:.1f} neighbours/particle, "
            f"dx {m.dx * 1e3:g} mm, dt {self.dt:.4e} s (CFL {self.dt * m.material.p_wave_speed / m.dx:.3f} x dx/c_p), "
            f"device {self.device}, damage {'on' if self.solver.damage_enabled else 'off'}"
        )

    def say(self, text: str) -> None:
        if not self.quiet:
            print(text, flush=True)

    @staticmethod
    def say_error(text: str) -> None:
        """Errors are printed also with quiet=True (on stderr)."""
        print(text, file=sys.stderr, flush=True)

    def host(self) -> dict:
        """Host snapshots of the state arrays. On the CPU wp.array.numpy() is a view of the
        device memory, which the next steps overwrite: copied, so that a record, the last good
        state kept for a failure report, and what the scene's probes keep stay what they were."""
        host = self.state.numpy()
        host.update(self.solver.output_arrays())
        if self.device.is_cpu:
            host = {k: v.copy() for k, v in host.items()}
        return host

    def record(self, history_rec, frames) -> None:
        host = self.host()
        step, time = self.state.step, self.state.time
        figures = self.guard.check(host, step, time)
        row = {"time": time, "step": float(step)}
        row.update(self.scene.measure(self.model, host, time))
        missing = [
            k
            for k in ("kinetic_energy", "strain_energy", "contact_energy", "viscous_dissipation", "hourglass_dissipation",
                      "external_work")
            if k not in row
        ]
        if missing:
            e = energies(self.model, host)
            row.update({k: e[k] for k in missing})
        row.update(
            self.ledger.measure(host, time, row, particle_contact=bool(getattr(self.solver, "contact_active", False)))
        )
        row.update(figures)
        self.guard.check_energy(row["energy_excess"], self.ledger.supplied, host, step, time)
        self.history.append(row)
        if history_rec is not None:
            history_rec.record(row)
        if frames is not None and time + 0.5 * self.dt >= self._next_frame:
            frames.write(self.model, host, time, step, self.scene.fragment_ids(self.model, host))
            self._frame_entries = list(frames.entries)
            self._next_frame += self.frame_interval
        self._last_good = (host, time, step)

    def config(self) -> dict:
        m = self.model
        return {
            "scene": self.scene.name,
            "params": self.scene.p,
            "material": m.material.as_dict(),
            "dx": m.dx,
            "smoothing_length": m.smoothing_length,
            "particles": m.particle_count,
            "pairs": m.pair_count,
            "dt": self.dt,
            "stable_dt": self.solver.stable_time_step(),
            "cfl_factor": CFL_FACTOR,
            "frame_interval": self.frame_interval,
            "checkpoint_interval": self.checkpoint_interval,
            "domain_padding": self.guard.domain_padding,
            "solver": {
                "damage": self.solver.damage_enabled,
                "hourglass_alpha": self.solver.hourglass_alpha,
                "viscosity_alpha": self.solver.viscosity_alpha,
                "viscosity_beta": self.solver.viscosity_beta,
                "release_time": self.solver.release_time,
            },
            "device": str(self.device),
            "versions": versions(),
            "command": sys.argv,
        }

    def execute(self) -> dict:
        """Run to the scene's answer or its time cap; returns the summary.

        Raises SimulationError when a guard fails (after writing the last good frame, a
        diagnostic VTK, checkpoint_failed.npz and a failed summary.json), RunInterrupted
        on SIGINT / SIGTERM (after a checkpoint to resume from).
        """
        self.say(self.banner())
        history_rec = frames = None
        if self.out is not None:
            if self._resumed:
                history_rec = HistoryRecorder(self.out / "history.csv", rows=self.history)
                frames = FrameRecorder(self.out, existing=self._frame_entries)
                frames.write_index()
                self.say(
                    f"resuming from step {self.state.step}, time {self.state.time:.6e} s "
                    f"({self.resumes[-1]['checkpoint']})"
                )
            else:
                write_json_atomic(self.out / "config.json", self.config())
                history_rec = HistoryRecorder(self.out / "history.csv")
                frames = FrameRecorder(self.out)
            write_json_atomic(
                self.out / "summary.json", {"status": "running", "step": self.state.step, "resumes": self.resumes}
            )
        self._history_rec, self._frames = history_rec, frames
        record_every = max(1, int(round(self.scene.record_interval / self.dt)))
        max_steps = int(np.ceil(self.scene.duration / self.dt))
        stopped = "time cap"
        self._t0 = wallclock.perf_counter()
        previous_handlers = self._install_signal_handlers()
        try:
            with wp.ScopedDevice(self.device):
                if not self._resumed:
                    self.solver.update_forces(self.state)
                    self.record(history_rec, frames)
                progress = _progress(max_steps, self.quiet, self.state.step)
                while self.state.step < max_steps:
                    self.solver.step(self.state, self.state_next, self.dt)
                    self.state, self.state_next = self.state_next, self.state
                    if self.state.step % record_every == 0 or self.state.step == max_steps:
                        self.record(history_rec, frames)
                        progress.update(self.state.step - progress.n)
                        if self.scene.done(self.history):
                            stopped = "answered"
                            break
                    if self.checkpoint_interval > 0.0 and self.state.time + 0.5 * self.dt >= self._next_checkpoint:
                        while self._next_checkpoint <= self.state.time + 0.5 * self.dt:
                            self._next_checkpoint += self.checkpoint_interval
                        self.write_checkpoint(self._host_now())
                    if self._signal is not None:
                        self._interrupt()
                progress.close()
                wp.synchronize_device(self.device)
        except SimulationError as exc:
            self._fail(exc)
            raise
        except RunInterrupted as exc:
            self.say_error(f"error termination: {exc}")
            raise
        except BaseException as exc:
            self._fail_unexpected(exc)
            raise
        finally:
            self._restore_signal_handlers(previous_handlers)
            self.wall_seconds = self._wall()
            self._t0 = None
            if history_rec is not None:
                history_rec.close()
        summary = {"status": "completed", "stopped": stopped, "error": None}
        summary.update(self.run_figures())
        # range over the rows once 1% of the final energy is in: before, the ratio of two tiny
        # numbers reflects the first-order work sum at first contact, not the run
        initial = self.ledger.initial_energy or 0.0
        supplied = np.array([initial + r["external_work"] for r in self.history])
        loaded = [r["energy_balance_error"] for r, s in zip(self.history, supplied, strict=True)
                  if s >= 0.01 * supplied[-1]]
        summary.update(
            energy_balance_error=self.history[-1]["energy_balance_error"],
            energy_balance_error_min=min(loaded, default=0.0),
            energy_balance_error_max=max(loaded, default=0.0),
        )
        summary.update(self.scene.summarize(self.history, self.model))
        if self.resumes:
            summary["resumes"] = self.resumes
        if self.out is not None:
            host = self.host()
            frames.write(self.model, host, self.state.time, self.state.step, self.scene.fragment_ids(self.model, host))
            self._frame_entries = list(frames.entries)
            self.write_checkpoint(host, status="completed", resumable=False)
            write_json_atomic(self.out / "summary.json", summary)
        self.say("normal termination")
        return summary

    def _host_now(self) -> dict:
        """The host copy of the current state, reusing the record's if it is of this step."""
        if self._last_good is not None and self._last_good[2] == self.state.step:
            return self._last_good[0]
        return self.host()

    def _interrupt(self) -> None:
        name = signal.Signals(self._signal).name
        where = f"at step {self.state.step}, time {self.state.time:.6e} s"
        path = self.write_checkpoint(self._host_now()) if self.out is not None else None
        if self.out is not None:
            write_json_atomic(
                self.out / "summary.json",
                {
                    "status": "interrupted",
                    "signal": name,
                    "step": self.state.step,
                    "time": self.state.time,
                    "checkpoint": path.name,
                    "resume": f"gpdwarp run --resume {self.out}",
                    "resumes": self.resumes,
                    **self.run_figures(),
                },
            )
        hint = f"; checkpoint written, continue with: gpdwarp run --resume {self.out}" if path else ""
        raise RunInterrupted(f"interrupted by {name} {where}{hint}", int(self._signal))

    def _fail(self, exc: SimulationError) -> None:
        """Leave a readable record of a failed run: last good frame, diagnostic VTK, checkpoint, summary."""
        files, problems = {}, []
        if self.out is not None:
            bad = self.host()  # the guards check the current state: this is the one refused
            if self._last_good is not None and self._frames is not None:
                host, t, step = self._last_good
                try:
                    path = self._frames.write(self.model, host, t, step, self.scene.fragment_ids(self.model, host))
                    files["last_good_frame"] = str(path.relative_to(self.out))
                except Exception as e:  # noqa: BLE001 - the failure report must get written
                    problems.append(f"last good frame: {e}")
            try:
                path = write_diagnostic(
                    self.out / "diagnostics", self.model, exc, bad, self._last_good[0] if self._last_good else None
                )
                files["diagnostic"] = str(path.relative_to(self.out))
            except Exception as e:  # noqa: BLE001
                problems.append(f"diagnostic VTK: {e}")
            try:
                path = self.write_checkpoint(bad, name=ckpt.FAILED_NAME, status="failed", resumable=False)
                files["failed_state"] = path.name
            except Exception as e:  # noqa: BLE001
                problems.append(f"checkpoint: {e}")
            if (self.out / ckpt.CHECKPOINT_NAME).exists():
                files["last_checkpoint"] = ckpt.CHECKPOINT_NAME
            summary = {
                "status": "failed",
                "stopped": "guard",
                "error": str(exc),
                "failure": exc.as_dict(),
                "last_good": {"step": self._last_good[2], "time": self._last_good[1]} if self._last_good else None,
                "files": files,
                "problems": problems,
                "resumes": self.resumes,
            }
            summary.update(self.run_figures())
            write_json_atomic(self.out / "summary.json", summary)
        self.say_error(f"error termination: {exc}")
        for p in problems:
            self.say_error(f"  (could not write {p})")

    def _fail_unexpected(self, exc: BaseException) -> None:
        status = "interrupted" if isinstance(exc, KeyboardInterrupt) else "failed"
        text = f"{type(exc).__name__}: {exc}"
        if self.out is not None:
            try:
                summary = {"status": status, "stopped": "exception", "error": text, "resumes": self.resumes}
                if (self.out / ckpt.CHECKPOINT_NAME).exists():
                    summary["files"] = {"last_checkpoint": ckpt.CHECKPOINT_NAME}
                summary.update(self.run_figures())
                write_json_atomic(self.out / "summary.json", summary)
            except Exception:  # noqa: BLE001 - the original exception is the one to report
                pass
        self.say_error(f"error termination: {text}")

    def _install_signal_handlers(self):
        if threading.current_thread() is not threading.main_thread():
            return None
        self._signal = None

        def handler(signum, frame):
            if self._signal is not None:  # a second signal: stop now
                raise KeyboardInterrupt
            self._signal = signum

        previous = {}
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, handler)
        # a signal that reached a study's pool process before this run could handle it
        from gpdwarp.pool import take_pending_signal

        self._signal = take_pending_signal()
        return previous

    @staticmethod
    def _restore_signal_handlers(previous) -> None:
        for sig, h in (previous or {}).items():
            signal.signal(sig, h)

    def _wall(self) -> float:
        """Wall time [s] of this run, over all its resumes."""
        return self.wall_seconds + (wallclock.perf_counter() - self._t0 if self._t0 is not None else 0.0)

    def run_figures(self) -> dict:
        steps = self.state.step
        wall = self._wall()
        return {
            "particles": self.model.particle_count,
            "neighbours_per_particle": self.model.neighbours_per_particle,
            "steps": steps,
            "dt": self.dt,
            "simulated_time": self.state.time,
            "wall_seconds": wall,
            "particle_steps_per_second": self.model.particle_count * steps / max(wall, 1e-12),
        }


def write_diagnostic(directory: Path, model, exc: SimulationError, host: dict, good: dict | None) -> Path:
    """VTK (.vtu) of the particles a guard refused: their values now and at the last good record."""
    import meshio

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    idx = exc.particles[:DIAGNOSTIC_PARTICLES]
    if idx.size == 0:
        idx = np.arange(model.particle_count)[:DIAGNOSTIC_PARTICLES]
    X = model.reference_positions_host[idx].astype(np.float64)
    u = host["particle_displacement"][idx].astype(np.float64)
    u_good = good["particle_displacement"][idx].astype(np.float64) if good is not None else np.zeros_like(u)
    shown = np.where(np.isfinite(u), u, u_good)
    data = {
        "particle_id": idx.astype(np.int32),
        "displacement": u.astype(np.float32),
        "velocity": host["particle_velocity"][idx].astype(np.float32),
        "stress": host["particle_stress"][idx].reshape(idx.size, 9).astype(np.float32),
        "damage_mode": host["particle_damage"][idx].astype(np.int32),
        "damage_time": host["particle_damage_time"][idx].astype(np.float32),
        "last_good_displacement": u_good.astype(np.float32),
    }
    if good is not None:
        data["last_good_velocity"] = good["particle_velocity"][idx].astype(np.float32)
    name = f"failure_step_{exc.step if exc.step is not None else 0:06d}.vtu"
    path = directory / name
    tmp = directory / (name + ".tmp.vtu")
    cells = [("vertex", np.arange(idx.size, dtype=np.int64).reshape(-1, 1))]
    meshio.write(tmp, meshio.Mesh(X + shown, cells, point_data=data), binary=True)
    os.replace(tmp, path)
    return path


def _progress(total: int, quiet: bool, initial: int = 0):
    from tqdm import tqdm

    disable = quiet or not sys.stderr.isatty()
    return tqdm(total=total, initial=initial, unit="step", disable=disable, dynamic_ncols=True, leave=False)
