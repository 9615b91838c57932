"""The run loop: scene -> model -> solver steps -> recorders -> run directory."""

from __future__ import annotations

import platform
import shutil
import sys
import time as wallclock
from pathlib import Path

import numpy as np
import warp as wp

from gpdwarp.params import ParameterError
from gpdwarp.recorders import FrameRecorder, HistoryRecorder, write_json_atomic
from gpdwarp.scene import Scene
from gpdwarp.solver import CFL_FACTOR, GPDSolver


class SimulationError(RuntimeError):
    """The state became invalid (non-finite values, particles lost); the message says where."""


def versions() -> dict:
    import gpdwarp

    return {
        "gpdwarp": gpdwarp.__version__,
        "warp": wp.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "platform": platform.platform(),
    }


def prepare_run_dir(out: Path, force: bool) -> Path:
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        if not force:
            raise ParameterError(f"run directory '{out}' exists and is not empty; choose another --out or pass --force to replace it")
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    return out


def check_finite(host: dict, step: int, time: float) -> None:
    for name in ("particle_displacement", "particle_velocity", "particle_stress"):
        a = host[name]
        bad = ~np.isfinite(a.reshape(a.shape[0], -1)).all(axis=1)
        if bad.any():
            i = int(np.argmax(bad))
            raise SimulationError(f"non-finite {name} at step {step}, time {time:.6e} s, particle {i} ({int(bad.sum())} particles)")


class Run:
    """One simulation of a scene, recording into `out` (None: record nothing, for tests and benchmarks)."""

    def __init__(self, scene: Scene, out: Path | None = None, device=None, dt: float | None = None,
                 frame_interval: float | None = None, force: bool = False, quiet: bool = False):
        self.scene = scene
        self.device = wp.get_device(device)
        self.quiet = quiet
        with wp.ScopedDevice(self.device):
            self.model, solver_options = scene.build(self.device)
        self.solver = GPDSolver(self.model, **solver_options)
        stable = self.solver.stable_time_step()
        if dt is not None:
            if not (dt > 0.0):
                raise ParameterError(f"dt = {dt!r} is not accepted: a positive time step [s] up to the stable {stable:.4e} s is")
            if dt > stable * (1.0 + 1e-9):
                raise ParameterError(f"dt = {dt:.4e} s exceeds the stable time step {stable:.4e} s "
                                     f"(CFL factor {CFL_FACTOR} x dx / c_p); accepted is 0 < dt <= {stable:.4e} s")
        self.dt = float(dt if dt is not None else stable)
        self.out = prepare_run_dir(out, force) if out is not None else None
        self.frame_interval = frame_interval if frame_interval is not None else scene.frame_interval
        self.state = self.model.state()
        self.state_next = self.model.state()
        self.history: list[dict] = []
        self.wall_seconds = 0.0

    def banner(self) -> str:
        m = self.model
        return (f"gpdwarp {self.scene.name}: {m.particle_count} particles, {m.neighbours_per_particle:.1f} neighbours/particle, "
                f"dx {m.dx * 1e3:g} mm, dt {self.dt:.4e} s (CFL {self.dt * m.material.p_wave_speed / m.dx:.3f} x dx/c_p), "
                f"device {self.device}, damage {'on' if self.solver.damage_enabled else 'off'}")

    def say(self, text: str) -> None:
        if not self.quiet:
            print(text, flush=True)

    def host(self) -> dict:
        return self.state.numpy()

    def record(self, history_rec, frames) -> None:
        host = self.host()
        check_finite(host, self.state.step, self.state.time)
        row = {"time": self.state.time, "step": float(self.state.step)}
        row.update(self.scene.measure(self.model, host, self.state.time))
        self.history.append(row)
        if history_rec is not None:
            history_rec.record(row)
        if frames is not None and self.state.time + 0.5 * self.dt >= self._next_frame:
            frames.write(self.model, host, self.state.time, self.state.step, self.scene.fragment_ids(self.model, host))
            self._next_frame += self.frame_interval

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
            "solver": {
                "damage": self.solver.damage_enabled,
                "hourglass_alpha": self.solver.hourglass_alpha,
                "viscosity_alpha": self.solver.viscosity_alpha,
                "viscosity_beta": self.solver.viscosity_beta,
            },
            "device": str(self.device),
            "versions": versions(),
            "command": sys.argv,
        }

    def execute(self) -> dict:
        """Run to the scene's answer or its time cap; returns the summary."""
        self.say(self.banner())
        history_rec = frames = None
        if self.out is not None:
            write_json_atomic(self.out / "config.json", self.config())
            write_json_atomic(self.out / "summary.json", {"status": "running"})
            history_rec = HistoryRecorder(self.out / "history.csv")
            frames = FrameRecorder(self.out)
        self._next_frame = 0.0
        record_every = max(1, int(round(self.scene.record_interval / self.dt)))
        max_steps = int(np.ceil(self.scene.duration / self.dt))
        status, error = "completed", None
        t0 = wallclock.perf_counter()
        try:
            with wp.ScopedDevice(self.device):
                self.solver.update_forces(self.state)
                self.record(history_rec, frames)
                progress = _progress(max_steps, self.quiet)
                while self.state.step < max_steps:
                    self.solver.step(self.state, self.state_next, self.dt)
                    self.state, self.state_next = self.state_next, self.state
                    if self.state.step % record_every == 0 or self.state.step == max_steps:
                        self.record(history_rec, frames)
                        progress.update(self.state.step - progress.n)
                        if self.scene.done(self.history):
                            status = "answered"
                            break
                progress.close()
                wp.synchronize_device(self.device)
        except (SimulationError, KeyboardInterrupt) as exc:
            status, error = "failed", str(exc) or type(exc).__name__
        finally:
            self.wall_seconds = wallclock.perf_counter() - t0
            if history_rec is not None:
                history_rec.close()
        summary = {"status": "failed" if error else "completed", "stopped": status, "error": error}
        summary.update(self.run_figures())
        if not error:
            summary.update(self.scene.summarize(self.history, self.model))
        if self.out is not None:
            if frames is not None and not error:
                host = self.host()
                frames.write(self.model, host, self.state.time, self.state.step, self.scene.fragment_ids(self.model, host))
            write_json_atomic(self.out / "summary.json", summary)
        self.say(("error termination: " + error) if error else "normal termination")
        if error:
            raise SimulationError(error)
        return summary

    def run_figures(self) -> dict:
        steps = self.state.step
        return {
            "particles": self.model.particle_count,
            "neighbours_per_particle": self.model.neighbours_per_particle,
            "steps": steps,
            "dt": self.dt,
            "simulated_time": self.state.time,
            "wall_seconds": self.wall_seconds,
            "particle_steps_per_second": self.model.particle_count * steps / max(self.wall_seconds, 1e-12),
        }


def _progress(total: int, quiet: bool):
    from tqdm import tqdm

    disable = quiet or not sys.stderr.isatty()
    return tqdm(total=total, unit="step", disable=disable, dynamic_ncols=True, leave=False)
