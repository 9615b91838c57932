"""Off-screen renders of a run directory's VTK frames: per-frame PNGs, a crack-evolution strip, a movie.

Damaged particles (damage_mode != 0) are drawn opaque red; intact rock is coloured by the axial stress
-stress_yy in MPa (compression positive; `color="stress"`, the default) or drawn translucent grey
(`color="grey"`). Three views share one camera each for the whole run, computed once from the first
frame's bounds:

    front    looking along -z at the whole specimen
    oblique  from front-right-above, the whole specimen
    cut      looking along -z at the mid-plane slab |z_ref - z_mid| < dx, z_ref the reference position
             (point - displacement), which shows cracks inside the specimen

One `FrameRenderer` owns one pyvista Plotter for all frames and views; each render replaces the named
actors of the previous one, so rendering hundreds of frames keeps memory flat (see
`gpdwarp.render.memcheck`).
"""

from __future__ import annotations

import json
import math
import os
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

VIEWS = ("front", "oblique", "cut")
COLORS = ("stress", "grey")
DAMAGE_RGB = (1.0, 0.0, 0.0)
INTACT_GREY = (0.55, 0.55, 0.55)
GREY_OPACITY = 0.18
BACKGROUND = "white"
STRESS_NAME = "axial stress [MPa]"
STRESS_CMAP = "viridis"  # has no red in it, so damaged (red) particles stay unmistakable
OBLIQUE_DIRECTION = (1.0, 0.75, 1.6)  # camera direction from the specimen centre (x right, y up, z front)
CUT_TOLERANCE = 1.0e-3
GIF_MAX_FRAMES = 150
GIF_MAX_WIDTH = 960
STRIP_MAX_WIDTH = 3000


class RenderInputError(ValueError):
    """A run directory lacks what rendering needs; the message names the missing thing."""


@dataclass(frozen=True)
class FrameInfo:
    time: float  # simulated time [s], from frames.pvd
    path: Path  # the .vtu file

    @property
    def stem(self) -> str:
        return self.path.stem


def _prefer_headless_vtk() -> None:
    """Without an X display, pick VTK's EGL window directly (VTK otherwise tries X first and warns)."""
    if not os.environ.get("DISPLAY") and sys.platform.startswith("linux"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")


def _pyvista():
    _prefer_headless_vtk()
    import pyvista

    pyvista.OFF_SCREEN = True
    return pyvista


# --------------------------------------------------------------------------------------------- input


def list_frames(run_dir: Path) -> list[FrameInfo]:
    """The frames of a run in frames.pvd order (simulated time increasing); RenderInputError if none."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RenderInputError(f"run directory '{run_dir}' does not exist or is not a directory")
    pvd = run_dir / "frames.pvd"
    if not pvd.is_file():
        raise RenderInputError(f"no frames: '{pvd}' does not exist (was the run recorded with --out?)")
    try:
        root = ET.parse(pvd).getroot()
    except ET.ParseError as exc:
        raise RenderInputError(f"'{pvd}' is not a readable ParaView collection: {exc}") from None
    frames = []
    for ds in root.iter("DataSet"):
        path = run_dir / ds.get("file", "")
        if not path.is_file():
            raise RenderInputError(f"'{pvd}' lists '{ds.get('file')}', which does not exist in '{run_dir}'")
        frames.append(FrameInfo(float(ds.get("timestep", "nan")), path))
    if not frames:
        raise RenderInputError(f"no frames: '{pvd}' lists no data sets")
    return frames


def read_frame(path: Path):
    """One frame as a pyvista UnstructuredGrid (points = current positions, point data as recorded)."""
    pv = _pyvista()
    return pv.read(str(path))


def reference_points(mesh) -> np.ndarray:
    """Reference (undeformed) positions: point - displacement."""
    return np.asarray(mesh.points, dtype=np.float64) - np.asarray(mesh.point_data["displacement"], dtype=np.float64)


def estimate_dx(points: np.ndarray) -> float:
    """Median nearest-neighbour distance: the particle spacing of a lattice."""
    from scipy.spatial import cKDTree

    if len(points) < 2:
        return 1.0e-3
    d, _ = cKDTree(points).query(points, k=2)
    return float(np.median(d[:, 1]))


def run_dx(run_dir: Path, first_mesh) -> float:
    """Particle spacing from config.json, else estimated from the first frame."""
    cfg = Path(run_dir) / "config.json"
    try:
        dx = float(json.loads(cfg.read_text())["dx"])
        if dx > 0 and math.isfinite(dx):
            return dx
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return estimate_dx(reference_points(first_mesh))


def axial_stress_mpa(mesh, axis: int = 1) -> np.ndarray:
    """-stress[axis, axis] in MPa: compression positive (the recorded stress is tension-positive)."""
    return -np.asarray(mesh.point_data["stress"], dtype=np.float64)[:, 4 * axis] / 1.0e6


def damaged_mask(mesh) -> np.ndarray:
    return np.asarray(mesh.point_data["damage_mode"]) != 0


def stress_limits(meshes, axis: int = 1) -> tuple[float, float]:
    """Colour range [MPa] over the intact particles of the given frames (1st to 99th percentile)."""
    lo, hi = math.inf, -math.inf
    for mesh in meshes:
        s = axial_stress_mpa(mesh, axis)[~damaged_mask(mesh)]
        if s.size:
            a, b = np.percentile(s, [1.0, 99.0])
            lo, hi = min(lo, a), max(hi, b)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return (0.0, 1.0)
    if hi - lo < 1e-9 * max(1.0, abs(hi)) + 1e-12:
        lo, hi = lo - 0.5, hi + 0.5
    return (float(lo), float(hi))


def format_time(t: float) -> str:
    return f"t = {t * 1e6:.1f} \u00b5s" if abs(t) < 1.0e-1 else f"t = {t * 1e3:.2f} ms"


# ------------------------------------------------------------------------------------------ renderer


@dataclass(frozen=True)
class Camera:
    position: tuple
    focal_point: tuple
    up: tuple
    parallel_scale: float


class FrameRenderer:
    """Renders frames of one run with fixed cameras; reuse it for all frames, then close() it."""

    def __init__(self, first_mesh, dx: float, *, window_size=(800, 800), color: str = "stress",
                 clim: tuple[float, float] | None = None, axis: int = 1, show_time: bool = True):
        if color not in COLORS:
            raise ValueError(f"color {color!r} is not accepted; accepted: {', '.join(COLORS)}")
        self.pv = _pyvista()
        self.dx = float(dx)
        self.color = color
        self.axis = axis
        self.clim = tuple(clim) if clim is not None else stress_limits([first_mesh], axis)
        self.window_size = (int(window_size[0]), int(window_size[1]))
        self.show_time = show_time
        ref = reference_points(first_mesh)
        self.z_mid = 0.5 * (ref[:, 2].min() + ref[:, 2].max())
        self.cameras = self._cameras(np.asarray(first_mesh.points, dtype=np.float64))
        self.plotter = self.pv.Plotter(off_screen=True, window_size=list(self.window_size))
        self.plotter.set_background(BACKGROUND)
        self.plotter.enable_parallel_projection()
        self.renders = 0

    def _cameras(self, points: np.ndarray) -> dict[str, Camera]:
        lo, hi = points.min(axis=0), points.max(axis=0)
        centre = 0.5 * (lo + hi)
        ext = np.maximum(hi - lo, 1e-9)
        w, h = self.window_size
        aspect = w / h
        margin = 1.22  # room for the title line and the scalar bar
        # front and cut: look along -z; the specimen sits a little left of centre, the scalar bar right of it
        half_h = margin * 0.5 * max(ext[1], ext[0] / (0.78 * aspect))
        shift = 0.08 * half_h * aspect
        focal = centre + np.array([shift, 0.0, 0.0])
        dist = 10.0 * float(np.linalg.norm(ext))
        front = Camera(tuple(focal + [0.0, 0.0, dist]), tuple(focal), (0.0, 1.0, 0.0), half_h)
        d = np.asarray(OBLIQUE_DIRECTION, dtype=np.float64)
        d /= np.linalg.norm(d)
        radius = 0.5 * float(np.linalg.norm(ext))
        half_o = 1.08 * radius / min(1.0, 0.85 * aspect)
        # move the focal point to the screen's right (cross(up, d)), so the specimen sits left of the scalar bar
        right = np.cross((0.0, 1.0, 0.0), d)
        right /= np.linalg.norm(right)
        focal_o = centre + right * 0.12 * half_o * aspect
        oblique = Camera(tuple(focal_o + d * dist), tuple(focal_o), (0.0, 1.0, 0.0), half_o)
        return {"front": front, "oblique": oblique, "cut": front}

    def point_size(self, view: str) -> float:
        """Particle diameter in pixels: dx at the view's scale."""
        pixels_per_metre = self.window_size[1] / (2.0 * self.cameras[view].parallel_scale)
        return max(1.0, 0.95 * self.dx * pixels_per_metre)

    def _select(self, mesh, view: str):
        pts = np.asarray(mesh.points, dtype=np.float64)
        damaged = damaged_mask(mesh)
        keep = np.ones(len(pts), dtype=bool)
        if view == "cut":
            zref = reference_points(mesh)[:, 2]
            # the layers exactly dx away are left out (float32 positions make "< dx" flip for them),
            # so the slab is the one or two particle layers nearest the mid-plane
            keep = np.abs(zref - self.z_mid) < self.dx * (1.0 - CUT_TOLERANCE)
        return pts, damaged, keep

    def render(self, mesh, view: str, time: float | None = None, label: str | None = None) -> np.ndarray:
        """One image (H x W x 3 uint8) of `mesh` in `view`."""
        if view not in self.cameras:
            raise ValueError(f"view {view!r} is not accepted; accepted: {', '.join(VIEWS)}")
        pv, pl = self.pv, self.plotter
        pts, damaged, keep = self._select(mesh, view)
        size = self.point_size(view)
        intact = keep & ~damaged
        broken = keep & damaged
        common = dict(render_points_as_spheres=True, point_size=size, reset_camera=False)
        cloud = pv.PolyData(pts[intact])
        if not cloud.n_points:
            pl.remove_actor("intact")
        elif self.color == "stress":
            cloud.point_data[STRESS_NAME] = axial_stress_mpa(mesh, self.axis)[intact]
            pl.add_mesh(cloud, name="intact", scalars=STRESS_NAME, cmap=STRESS_CMAP, clim=self.clim,
                        scalar_bar_args=self._bar_args(), **common)
        else:
            pl.add_mesh(cloud, name="intact", color=INTACT_GREY, opacity=GREY_OPACITY, **common)
        if broken.any():
            pl.add_mesh(pv.PolyData(pts[broken]), name="damaged", color=DAMAGE_RGB, ambient=0.35, **common)
        else:
            pl.remove_actor("damaged")
        n_shown = int(keep.sum())
        text = label if label is not None else view
        if self.show_time and time is not None:
            text += f"   {format_time(time)}"
        text += f"\ndamaged {int(broken.sum())} of {n_shown} particles shown"
        pl.add_text(text, position="upper_left", font_size=self._font(11), color="black", name="label")
        cam = self.cameras[view]
        pl.camera.position = cam.position
        pl.camera.focal_point = cam.focal_point
        pl.camera.up = cam.up
        pl.camera.parallel_scale = cam.parallel_scale
        pl.reset_camera_clipping_range()
        pl.render()  # screenshot() renders only the first time; later it would return the previous image
        img = pl.screenshot(return_img=True)
        self.renders += 1
        return np.asarray(img)[:, :, :3].copy()

    def _bar_args(self) -> dict:
        comp = "xyz"[self.axis] * 2
        return dict(title=f"-stress_{comp} [MPa]\ncompression +", vertical=True, color="black",
                    position_x=0.86, position_y=0.2, width=0.06, height=0.6, fmt="%.1f",
                    title_font_size=self._font(14), label_font_size=self._font(13))

    def _font(self, size_at_800: int) -> int:
        """Font size scaled with the window height (pyvista sizes are fixed points)."""
        return max(7, round(size_at_800 * self.window_size[1] / 800))

    def close(self) -> None:
        if self.plotter is not None:
            self.plotter.close()
            self.plotter.deep_clean()
            self.plotter = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


# ------------------------------------------------------------------------------------------- outputs


def red_pixel_mask(img: np.ndarray) -> np.ndarray:
    """Pixels drawn by damaged particles: clearly red (shading keeps r high, g and b well below r)."""
    img = np.asarray(img, dtype=np.int32)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 90) & (g < 0.45 * r) & (b < 0.45 * r)


def select_frames(frames: list[FrameInfo], every: int = 1) -> list[FrameInfo]:
    """Every `every`-th frame from the first, plus the last one."""
    if every < 1:
        raise ValueError(f"every = {every!r} is not accepted; accepted: an integer >= 1")
    chosen = frames[::every]
    if chosen[-1] is not frames[-1]:
        chosen.append(frames[-1])
    return chosen


def evenly_spaced(frames: list, n: int) -> list:
    """n evenly spaced items from first to last (fewer when there are fewer)."""
    if n < 1:
        raise ValueError(f"n = {n!r} is not accepted; accepted: an integer >= 1")
    idx = sorted(set(np.linspace(0, len(frames) - 1, min(n, len(frames))).round().astype(int).tolist()))
    return [frames[i] for i in idx]


def _progress(iterable, total: int, desc: str):
    from tqdm import tqdm

    return tqdm(iterable, total=total, desc=desc, unit="frame", disable=not sys.stderr.isatty(),
                dynamic_ncols=True, leave=False)


def _write_png(path: Path, img: np.ndarray) -> None:
    import imageio.v3 as iio

    tmp = path.with_name(path.stem + ".tmp.png")
    iio.imwrite(tmp, img)
    os.replace(tmp, path)


def _downscale(img: np.ndarray, max_width: int) -> np.ndarray:
    if img.shape[1] <= max_width:
        return img
    from PIL import Image

    h = max(1, round(img.shape[0] * max_width / img.shape[1]))
    return np.asarray(Image.fromarray(img).resize((max_width, h), Image.LANCZOS))


def frame_png(out_dir: Path, view: str, frame: FrameInfo) -> Path:
    return Path(out_dir) / f"{view}_{frame.stem}.png"


def make_renderer(run_dir: Path, frames: list[FrameInfo], *, window_size=(800, 800), color="stress",
                  axis: int = 1, clim=None, clim_samples: int = 20) -> FrameRenderer:
    """A renderer for this run: camera from the first frame, stress range from up to `clim_samples` frames."""
    first = read_frame(frames[0].path)
    dx = run_dx(run_dir, first)
    if clim is None and color == "stress":
        clim = stress_limits((read_frame(f.path) for f in evenly_spaced(frames, clim_samples)), axis)
    return FrameRenderer(first, dx, window_size=window_size, color=color, clim=clim, axis=axis)


def render_frames(renderer: FrameRenderer, frames: list[FrameInfo], views, out_dir: Path) -> dict[str, list[Path]]:
    """One PNG per frame per view into out_dir; returns the paths per view in frame order."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = {v: [] for v in views}
    for frame in _progress(frames, len(frames), "render"):
        mesh = read_frame(frame.path)
        for view in views:
            path = frame_png(out_dir, view, frame)
            _write_png(path, renderer.render(mesh, view, frame.time))
            written[view].append(path)
        del mesh
    return written


def render_strip(renderer: FrameRenderer, frames: list[FrameInfo], views, path: Path, n: int = 5) -> Path:
    """Crack-evolution strip: n evenly spaced frames side by side, one row per view."""
    chosen = evenly_spaced(frames, n)
    rows = []
    for view in views:
        row = []
        for frame in chosen:
            row.append(renderer.render(read_frame(frame.path), view, frame.time))
        rows.append(np.hstack(row))
    strip = _downscale(np.vstack(rows), STRIP_MAX_WIDTH)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _write_png(path, strip)
    return path


def write_movie(images: dict[str, list[Path]], out_dir: Path, fps: float = 10.0, stem: str = "movie") -> list[Path]:
    """MP4 (every frame, views side by side, streamed) and GIF (at most GIF_MAX_FRAMES frames, at most
    GIF_MAX_WIDTH pixels wide, so its memory is bounded) from per-frame PNGs."""
    import imageio.v2 as iio2
    import imageio.v3 as iio

    views = [v for v in images if images[v]]
    if not views:
        return []
    n = min(len(images[v]) for v in views)
    out_dir = Path(out_dir)
    mp4, gif = out_dir / f"{stem}.mp4", out_dir / f"{stem}.gif"
    stride = max(1, math.ceil(n / GIF_MAX_FRAMES))
    gif_frames = []
    writer = iio2.get_writer(mp4, fps=fps, codec="libx264", quality=7, macro_block_size=16,
                             ffmpeg_log_level="error")
    try:
        for i in range(n):
            tile = np.hstack([iio.imread(images[v][i])[:, :, :3] for v in views])
            writer.append_data(_pad16(tile))
            if i % stride == 0 or i == n - 1:
                gif_frames.append(_downscale(tile, GIF_MAX_WIDTH))
    finally:
        writer.close()
    iio.imwrite(gif, np.stack(gif_frames), duration=int(round(1000.0 * stride / fps)), loop=0)
    return [mp4, gif]


def _pad16(img: np.ndarray) -> np.ndarray:
    """Pad to a multiple of 16 pixels with background white (libx264 / yuv420p need even sizes)."""
    h, w = img.shape[:2]
    ph, pw = (-h) % 16, (-w) % 16
    if ph or pw:
        img = np.pad(img, ((0, ph), (0, pw), (0, 0)), constant_values=255)
    return img
