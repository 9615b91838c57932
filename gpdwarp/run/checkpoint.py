"""Checkpoints: everything a run needs to continue bit for bit, in one NumPy .npz file.

A checkpoint holds the state arrays (State.ARRAY_FIELDS), the solver's arrays and flags,
step and time, the energy ledger, the history rows so far, the frame index, the recorder
and checkpoint schedules and the scene's probes (their plain-data attributes: numbers,
strings, arrays and containers of them). Metadata is JSON, stored in the archive as bytes;
nothing is pickled and loading uses `allow_pickle=False`, so a checkpoint is data only.

Files in a run directory: `checkpoint.npz` (the newest), `checkpoint.prev.npz` (the one
before it), `checkpoint_failed.npz` (the state a guard refused, for inspection; not for
resuming). A checkpoint is written to a temporary file, flushed to disk and renamed over
the old one after that has been renamed to `checkpoint.prev.npz`, so at every moment at
least one complete checkpoint exists.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import zipfile
from pathlib import Path

import numpy as np
import warp as wp

from gpdwarp.core.params import ParameterError

FORMAT = "gpdwarp-checkpoint"
VERSION = 1
CHECKPOINT_NAME = "checkpoint.npz"
PREVIOUS_NAME = "checkpoint.prev.npz"
FAILED_NAME = "checkpoint_failed.npz"

# solver attributes that are state (the rest are settings, compared on resume)
SOLVER_FLAGS = ("contact_active",)


# Fields of the model's parts added since checkpoints were first written: at their default they are left out
# of the fingerprint, so that a checkpoint written before them still resumes (its parts had them at that value)
LATER_FIELDS = {"Material": ("residual_friction",), "Plane": ("start_time",), "Cylinder": ("inside",)}


def part_repr(part) -> str:
    """The dataclass repr of a model's part (Material, Plane, ...), less its LATER_FIELDS at their default."""
    later = LATER_FIELDS.get(type(part).__name__, ())
    kept = [f for f in dataclasses.fields(part) if not (f.name in later and getattr(part, f.name) == f.default)]
    return f"{type(part).__qualname__}({', '.join(f'{f.name}={getattr(part, f.name)!r}' for f in kept)})"


def model_fingerprint(model) -> str:
    """SHA-256 of what the model is built from: a resumed run must rebuild the same one."""
    h = hashlib.sha256()
    for a in (
        model.reference_positions_host,
        model.sigma_c_host,
        model.particle_breakable_host,
        model.neighbour_offsets.numpy(),
        model.neighbour_indices.numpy()[: model.pair_count],
    ):
        h.update(np.ascontiguousarray(a).tobytes())
    planes = "[" + ", ".join(part_repr(p) for p in getattr(model, "planes", [])) + "]"
    cylinders = "[" + ", ".join(part_repr(c) for c in getattr(model, "cylinders", [])) + "]"
    h.update(f"({model.dx!r}, {part_repr(model.material)}, {planes}, {cylinders})".encode())
    if getattr(model, "pressure", None) is not None:
        h.update(repr(model.pressure).encode())
    return h.hexdigest()


# Solver -----------------------------------------------------------------------------------


def solver_arrays(solver) -> dict[str, np.ndarray]:
    """Host copies of every Warp array the solver and its damage law hold (caches, flags, counters,
    the law's history), by attribute name: the names a checkpoint has kept since before the laws had
    homes of their own, so older checkpoints load."""
    return {name: value.numpy() for name, value in solver.arrays().items()}


def solver_settings(solver) -> dict:
    return {k: v for k, v in solver.settings().items() if k not in SOLVER_FLAGS and k != "threads"}


def restore_solver(solver, state, arrays: dict, flags: dict, recompute_only: bool = False) -> None:
    """Bring the solver to where it was when the checkpoint was written.

    solver.reset_caches(state) recomputes the correction matrices and the contact activity
    from the state's damage; then the saved arrays and flags replace them (bit-identical
    continuation whatever the solver caches). recompute_only=True stops after reset_caches
    (used by tests to check what recomputation alone gives).
    """
    solver.reset_caches(state)
    if recompute_only:
        return
    targets = solver.arrays()
    for name, value in arrays.items():
        target = targets.get(name)
        if isinstance(target, wp.array) and tuple(target.shape) == value.shape[: target.ndim]:
            target.assign(value)
    for name in SOLVER_FLAGS:
        if name in flags:
            setattr(solver, name, flags[name])


# Plain-data snapshots of scene probes -------------------------------------------------------

# objects rebuilt from the model when the scene is built again, or holding device data
_SKIP_CLASSES = {"Model", "GPDSolver", "State", "FragmentCounter", "Material", "PaperPieceCounter",
                 "SeparatedPieceCounter"}


def _frozen(value) -> bool:
    """A frozen dataclass (a Placement): immutable, so the scene rebuilt from config.json holds the same one."""
    return dataclasses.is_dataclass(value) and not isinstance(value, type) and value.__dataclass_params__.frozen


def _is_project_object(value) -> bool:
    module = type(value).__module__ or ""
    return (
        hasattr(value, "__dict__") and module.split(".")[0] == "gpdwarp" and type(value).__name__ not in _SKIP_CLASSES
        and not _frozen(value)
    )


def snapshot(obj, arrays: dict, prefix: str = "scene", _seen=None) -> dict:
    """JSON tree of the plain-data attributes of `obj`, arrays placed into `arrays` by key.

    Attributes that are gpdwarp objects are descended into (and restored in place), so
    their identity (a probe's reference to a model plane) survives a restore. Anything
    else that is not plain data (Warp arrays, functions, foreign objects) is left out.
    """
    _seen = set() if _seen is None else _seen
    _seen.add(id(obj))
    tree = {}
    for name, value in vars(obj).items():
        key = f"{prefix}.{name}"
        if _is_project_object(value):
            if id(value) not in _seen:
                tree[name] = {"__object__": snapshot(value, arrays, key, _seen)}
            continue
        node = _encode(value, arrays, key)
        if node is not _SKIP:
            tree[name] = node
    return tree


def restore(obj, tree: dict, arrays) -> None:
    """Set the attributes of `obj` from a snapshot tree, in place."""
    for name, node in tree.items():
        if isinstance(node, dict) and "__object__" in node:
            target = getattr(obj, name, None)
            # a frozen one (a checkpoint written before they were left out) is the rebuilt scene's already
            if target is not None and not _frozen(target):
                restore(target, node["__object__"], arrays)
        elif name == "p" and isinstance(getattr(obj, name, None), dict):
            # a scene's parameters: one added since the checkpoint was written keeps the default it resolved to
            # (config.json's params built the scene; today's scene may have more)
            setattr(obj, name, {**obj.p, **_decode(node, arrays)})
        else:
            setattr(obj, name, _decode(node, arrays))


_SKIP = object()


def _encode(value, arrays: dict, key: str):
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        if value.dtype == object:
            return _SKIP
        arrays[key] = value
        return {"__array__": key}
    if isinstance(value, (list, tuple)):
        items = [_encode(v, arrays, f"{key}.{k}") for k, v in enumerate(value)]
        if any(i is _SKIP for i in items):
            return _SKIP
        return {"__tuple__" if isinstance(value, tuple) else "__list__": items}
    if isinstance(value, dict):
        items = [
            [_encode(k, arrays, f"{key}.k{n}"), _encode(v, arrays, f"{key}.v{n}")]
            for n, (k, v) in enumerate(value.items())
        ]
        if any(k is _SKIP or v is _SKIP for k, v in items):
            return _SKIP
        return {"__dict__": items}
    return _SKIP


def _decode(node, arrays):
    if isinstance(node, dict):
        if "__array__" in node:
            return np.array(arrays[node["__array__"]])
        if "__list__" in node:
            return [_decode(v, arrays) for v in node["__list__"]]
        if "__tuple__" in node:
            return tuple(_decode(v, arrays) for v in node["__tuple__"])
        if "__dict__" in node:
            return {_decode(k, arrays): _decode(v, arrays) for k, v in node["__dict__"]}
        raise ValueError(f"unknown snapshot node {sorted(node)}")
    return node


# Files --------------------------------------------------------------------------------------


def write_checkpoint(path: Path, meta: dict, arrays: dict[str, np.ndarray], keep_previous: bool = True) -> Path:
    """Write meta (JSON) and arrays to `path` atomically; the file it replaces becomes checkpoint.prev.npz."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    payload = {k: np.ascontiguousarray(v) for k, v in arrays.items()}
    text = json.dumps({"format": FORMAT, "version": VERSION, **meta}, default=_json_scalar)
    payload["_meta"] = np.frombuffer(text.encode(), dtype=np.uint8)
    with open(tmp, "wb") as f:
        np.savez(f, **payload)
        f.flush()
        os.fsync(f.fileno())
    if keep_previous and path.exists():
        os.replace(path, path.with_name(PREVIOUS_NAME))
    os.replace(tmp, path)
    _fsync_dir(path.parent)
    return path


def _json_scalar(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable in a checkpoint: {type(value).__name__}")


def _fsync_dir(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def read_checkpoint(path: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """(meta, arrays) of a checkpoint file; ValueError if it is not a complete gpdwarp checkpoint."""
    try:
        with np.load(Path(path), allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(f"'{path}' is not a readable checkpoint: {exc}") from None
    if "_meta" not in arrays:
        raise ValueError(f"'{path}' is not a gpdwarp checkpoint (no metadata)")
    meta = json.loads(arrays.pop("_meta").tobytes().decode())
    if meta.get("format") != FORMAT or meta.get("version") != VERSION:
        raise ValueError(
            f"'{path}' is a checkpoint of format {meta.get('format')!r} version {meta.get('version')!r}; "
            f"this gpdwarp reads {FORMAT!r} version {VERSION}"
        )
    return meta, arrays


def latest_checkpoint(run_dir: Path) -> tuple[Path, dict, dict]:
    """The newest readable checkpoint of a run directory (checkpoint.npz, else checkpoint.prev.npz)."""
    run_dir = Path(run_dir)
    problems = []
    for name in (CHECKPOINT_NAME, PREVIOUS_NAME):
        path = run_dir / name
        if not path.exists():
            continue
        try:
            meta, arrays = read_checkpoint(path)
            return path, meta, arrays
        except ValueError as exc:
            problems.append(str(exc))
    detail = ("; ".join(problems)) if problems else f"neither {CHECKPOINT_NAME} nor {PREVIOUS_NAME} exists"
    raise ParameterError(f"--resume '{run_dir}': no checkpoint to resume from ({detail})")


def split(arrays: dict, prefix: str) -> dict:
    """The arrays under `prefix.` with the prefix taken off."""
    n = len(prefix) + 1
    return {k[n:]: v for k, v in arrays.items() if k.startswith(prefix + ".")}


def table_to_array(rows: list[dict]) -> tuple[list[str], np.ndarray]:
    """History rows as (column names, float64 array [rows, columns]); exact for float values. The columns are
    every row's (a run resumed from an older gpdwarp's checkpoint may have retired or new ones), NaN where a
    row has none, as in history.csv."""
    if not rows:
        return [], np.zeros((0, 0))
    names = list(dict.fromkeys(k for r in rows for k in r))
    return names, np.array([[float(r.get(k, np.nan)) for k in names] for r in rows], dtype=np.float64).reshape(
        len(rows), len(names)
    )


def array_to_table(names: list[str], table: np.ndarray) -> list[dict]:
    return [{k: float(v) for k, v in zip(names, row, strict=True)} for row in table]
