"""Rendering and plotting (gpdwarp.render): frames read back, images, red damage area, memory, plots, CLI."""

from __future__ import annotations

import re
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from gpdwarp.run.recorders import FrameRecorder, read_history
from gpdwarp.render import frames as F
from gpdwarp.render import plots as P

FIELDS_VECTOR = {"displacement": 3, "velocity": 3, "stress": 9, "principal_stress": 3}
FIELDS_SCALAR = ("particle_id", "von_mises", "damage", "damage_mode", "damage_time", "sigma_c")
SMALL = (200, 200)  # images in these tests; big enough for ~15 px particles, small enough to be quick


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """ucs-elastic at dx = 5 mm to 1e-4 strain: 480 particles, 11 frames, a few seconds on a CPU."""
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios import get_scene

    out = tmp_path_factory.mktemp("render") / "run"
    scene = get_scene("ucs-elastic")({"dx": 0.005, "strain_end": 1.0e-4})
    Run(scene, out, device="cpu", quiet=True).execute()
    return out


@pytest.fixture(scope="module")
def crack_run(tmp_path_factory):
    """nscb on the rigid head under the default law (the fault law's crack band, since 2026-12-24) at dx = 2.5 mm
    to its end: 1232 particles, 31 frames, the last with 603 cracks (556 tensile, 47 shear) in
    frames/cracks_NNNNNN.vtu; a few seconds (967 cracks, 114 shear, before band cracks could be overtaken)."""
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios import get_scene

    out = tmp_path_factory.mktemp("render-cracks") / "run"
    scene = get_scene("nscb")({"dx": 0.0025, "loading": "platen"})
    Run(scene, out, device="cpu", quiet=True).execute()
    return out


# ---------------------------------------------------------------------------------- (a) frames on disk


def test_a_placed_run_is_drawn_in_its_native_frame(tiny_run, tmp_path):
    """ucs-elastic moved to (5, 0, -2) m and turned onto x writes its frames in the user's
    coordinates; read back for rendering they are the unplaced run's frames, so every view, cut
    and axial stress is the same. Tolerances: 1e-3 (displacement) and 1e-2 (stress) of their
    largest values. The turn rounds in another summation order (tests/test_placement.py), and
    the platen contact, switching on and off at a radius a hair under dx/2, amplifies rounding in
    this short dynamic run: measured 2.7e-4 and 2.4e-3 for the turn, 2.0e-4 and 1.9e-3 for the
    same run with its platen speed changed by 2^-20."""
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios import get_scene

    out = tmp_path / "placed"
    params = {"dx": 0.005, "strain_end": 1.0e-4, "origin_x": 5.0, "origin_z": -2.0, "load_axis": "x"}
    Run(get_scene("ucs-elastic")(params), out, device="cpu", quiet=True).execute()
    placed, plain = F.list_frames(out), F.list_frames(tiny_run)
    assert len(placed) == len(plain)
    raw = F.read_frame(placed[-1].path, native=False)
    assert raw.points[:, 0].min() > 4.99 and raw.points[:, 2].max() < -1.9  # written where the user put it
    a, b = F.read_frame(placed[-1].path), F.read_frame(plain[-1].path)
    u_max = np.abs(np.asarray(b.point_data["displacement"])).max()
    np.testing.assert_allclose(a.points, b.points, rtol=0, atol=1e-3 * u_max)
    for name, tol in (("displacement", 1e-3), ("stress", 1e-2)):
        x, y = np.asarray(a.point_data[name]), np.asarray(b.point_data[name])
        np.testing.assert_allclose(x, y, rtol=0, atol=tol * np.abs(y).max())
    assert np.abs(F.axial_stress_mpa(a)).max() > 1.0  # the load is along the native y again


def test_frames_read_back_with_meshio_and_pyvista(tiny_run):
    import meshio
    import pyvista

    frames = F.list_frames(tiny_run)
    assert len(frames) >= 3
    n = None
    ref0 = None
    for frame in frames:
        m = meshio.read(frame.path)
        n = n or len(m.points)
        assert m.points.shape == (n, 3)
        assert m.cells[0].type == "vertex" and m.cells[0].data.shape == (n, 1)
        for name, comps in FIELDS_VECTOR.items():
            assert m.point_data[name].shape == (n, comps), name
        for name in FIELDS_SCALAR:
            assert m.point_data[name].shape in ((n,), (n, 1)), name
        # every frame holds the same particles: point - displacement is the reference lattice;
        # displacements are ~1e-6 m stored as float32 (relative 6e-8), so 1e-9 m is generous
        ref = m.points - m.point_data["displacement"]
        ref0 = ref if ref0 is None else ref0
        np.testing.assert_allclose(ref, ref0, rtol=0, atol=1e-9)
        # principal stresses are the eigenvalues of the stress tensor, descending (float32 data: 1e-4 of the
        # largest stress magnitude covers the rounding of both arrays)
        sigma = m.point_data["stress"].reshape(n, 3, 3).astype(np.float64)
        eig = np.linalg.eigvalsh(sigma)[:, ::-1]
        scale = max(1.0, float(np.abs(sigma).max()))
        np.testing.assert_allclose(m.point_data["principal_stress"], eig, rtol=0, atol=1e-4 * scale)
        assert np.all(np.diff(m.point_data["principal_stress"], axis=1) <= 1e-4 * scale)
        assert np.all(m.point_data["von_mises"] >= 0)
        # ucs-elastic has no damage: all intact, damage_time -1
        assert set(np.unique(m.point_data["damage_mode"])) == {0}
        assert np.all(m.point_data["damage"] == 0) and np.all(m.point_data["damage_time"] == -1)

        # pyvista reads the same file to the same arrays
        g = pyvista.read(frame.path)
        assert g.n_points == n
        for name in (*FIELDS_VECTOR, *FIELDS_SCALAR):
            np.testing.assert_array_equal(np.asarray(g.point_data[name]).reshape(m.point_data[name].shape),
                                          m.point_data[name], err_msg=name)

    times = np.array([f.time for f in frames])
    assert times[0] == 0.0 and np.all(np.diff(times) > 0), "frames.pvd timesteps must increase"
    assert len({f.path.name for f in frames}) == len(frames), "each frame listed once"
    # pyvista's own .pvd reader sees the same times
    reader = pyvista.get_reader(str(tiny_run / "frames.pvd"))
    np.testing.assert_allclose(reader.time_values, times, rtol=1e-12, atol=0)
    # the timestep of each frame is the history time of the step in its file name; the .pvd prints
    # 10 significant digits (relative error <= 5e-10), history.csv is exact, hence rtol 1e-8
    history = {int(r["step"]): r["time"] for r in read_history(tiny_run / "history.csv")}
    for frame in frames:
        step = int(re.fullmatch(r"frame_(\d+)", frame.stem).group(1))
        assert step in history, f"frame {frame.stem} has no history row"
        np.testing.assert_allclose(frame.time, history[step], rtol=1e-8, atol=1e-15)


# ---------------------------------------------------------------------------------- (b) images


def _non_background(img):
    return float((img.min(axis=2) < 250).mean())


def test_renders_are_not_blank(tiny_run):
    frames = F.list_frames(tiny_run)
    first = F.read_frame(frames[0].path)
    last = F.read_frame(frames[-1].path)
    with F.make_renderer(tiny_run, frames, window_size=SMALL) as r:
        # baseline: the same frame moved 1 m off the fixed camera, so only the label and scalar bar remain
        away = first.copy()
        away.points = away.points + np.array([1.0, 1.0, 0.0])
        for view in F.VIEWS:
            empty = r.render(away, view, 0.0)
            img = r.render(last, view, frames[-1].time)
            assert img.shape == (SMALL[1], SMALL[0], 3) and img.dtype == np.uint8
            # the label and the bar alone give a pixel std of ~30 grey levels (measured: 32 at 240 px);
            # the specimen (~40 % of the view, particle colours and shading against white) adds far more
            # (measured 80-95), so "+20 grey levels above the label-only image" separates the two with margin
            assert img.std() > empty.std() + 20.0, view
            # the specimen covers 40-46 % of the window in these views (camera margin 1.22); the label
            # and bar alone cover ~5 %, so 20 % can only be met when particles are drawn
            assert _non_background(img) > 0.20 > _non_background(empty), view


# ---------------------------------------------------------------------------------- (c) red area grows


def _synthetic_run(path, dx=0.005):
    """Three frames of a 10 x 12 x 4 lattice written by FrameRecorder: no damage, a short crack, long cracks."""
    nx, ny, nz = 10, 12, 4
    ijk = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1).reshape(-1, 3)
    ref = (ijk + 0.5) * dx
    n = len(ref)
    model = SimpleNamespace(particle_count=n, reference_positions_host=ref, sigma_c_host=np.full(n, 5.0e6))
    stress = np.zeros((n, 3, 3))
    stress[:, 1, 1] = -np.linspace(0.0, 60e6, n)  # spread over the whole colour map: no colour may pass as red
    i, j, k = ijk.T
    early = (i == 4) & (j >= 5) & (j <= 6)  # short crack through the thickness
    late_through = i == 4  # the crack has run the full height
    late_inside = (i == 7) & (k >= 1) & (k <= 2)  # a second crack inside only (the mid-plane layers)
    modes = [np.zeros(n, np.int32), np.where(early, 1, 0), np.where(late_through, 1, np.where(late_inside, 2, 0))]
    rec = FrameRecorder(path)
    for step, mode in enumerate(modes):
        host = {
            "particle_stress": stress,
            "particle_displacement": np.zeros((n, 3)),
            "particle_velocity": np.zeros((n, 3)),
            "particle_damage": mode.astype(np.int32),
            "particle_damage_time": np.where(mode != 0, 1e-6 * step, -1.0),
        }
        rec.write(model, host, time=1e-5 * step, step=step)
    # visible damaged particles: front view sees the k = 3 layer, the cut (k = 1, 2) sees the k = 2 layer
    return {"front": (0, 2, 12), "cut": (0, 2, 24)}


def test_red_area_grows_with_damage(tmp_path):
    visible = _synthetic_run(tmp_path)
    frames = F.list_frames(tmp_path)
    meshes = [F.read_frame(f.path) for f in frames]
    assert F.run_dx(tmp_path, meshes[0]) == pytest.approx(0.005, rel=1e-6)  # no config.json: estimated
    red = {}
    with F.make_renderer(tmp_path, frames, window_size=(320, 320)) as r:
        for view in ("front", "cut"):
            red[view] = [int(F.red_pixel_mask(r.render(m, view, f.time)).sum()) for m, f in zip(meshes, frames)]
    with F.make_renderer(tmp_path, frames, window_size=(320, 320), color="grey") as r:
        red["grey front"] = [int(F.red_pixel_mask(r.render(meshes[2], "front", 0.0)).sum())]

    for view in ("front", "cut"):
        none, early, late = red[view]
        # intact particles (viridis over the full stress range), label and bar are never counted as red
        assert none == 0, view
        assert late > early > 0, view
        # particles do not overlap (drawn at 0.95 dx) and share one projection scale, so red area is
        # proportional to the visible damaged particles; 20 % allows for edge pixels of the shaded spheres
        expected = visible[view][2] / visible[view][1]
        assert late / early == pytest.approx(expected, rel=0.2), (view, red[view])
    # the crack inside the specimen shows in the cut but not in the opaque front view ...
    assert red["cut"][2] > 1.6 * red["front"][2]
    # ... and through the translucent grey rock of the grey mode
    assert red["grey front"][0] > 1.3 * red["front"][2]


# ---------------------------------------------------------------------------------- (d) crack faces


def _crack_pixels(img):
    """Pixels of the tensile (blue) and shear (magenta) crack faces. Shaded to half brightness they still count;
    no colour of viridis or of the broken-fraction reds, opaque or blended with the white background, does."""
    img = np.asarray(img, dtype=np.int32)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    tensile = (b > 90) & (r < 0.2 * b) & (g < 0.7 * b)
    shear = (r > 90) & (b > 80) & (g < 0.2 * np.minimum(r, b))
    return int(tensile.sum()), int(shear.sum())


def test_crack_faces_are_drawn_in_their_planes_by_mode(crack_run, tiny_run, tmp_path, capsys):
    import imageio.v3 as iio

    from gpdwarp.cli import main

    frames = F.list_frames(crack_run)
    last = frames[-1]
    mesh, cracks = F.read_frame(last.path), F.read_cracks(last)
    assert F.fractional_damage(mesh) and not F.fractional_damage(F.read_frame(F.list_frames(tiny_run)[0].path))
    n = cracks.n_points
    modes = np.asarray(cracks.point_data["mode"])
    assert n > 100 and set(np.unique(modes)) == {1, 2}, "the run must end with tensile and shear cracks"

    # one disc per crack, centred at its particle, lying in the crack's plane
    dx = F.run_dx(crack_run, mesh)
    assert dx == pytest.approx(0.0025)
    glyphs, shown, total = F.crack_glyphs(cracks, dx)
    disc = F.crack_disc(dx)
    assert shown == total == n
    assert glyphs.n_points == n * disc.n_points and glyphs.n_cells == n * disc.n_cells
    copies = np.asarray(glyphs.points, dtype=np.float64).reshape(n, disc.n_points, 3)
    centres = np.asarray(cracks.points, dtype=np.float64)
    # float32 glyph points (~1e-8 m rounding) against a disc of radius 2 mm: 1e-3 dx is tight and safe
    np.testing.assert_allclose(copies.mean(axis=1), centres, rtol=0, atol=1e-3 * dx)
    offset = copies - centres[:, None, :]
    normal = np.asarray(cracks.point_data["normal"], dtype=np.float64)
    signed = np.einsum("nkc,nc->nk", offset, normal)
    assert np.abs(signed).max() <= 0.5 * F.CRACK_DISC_THICKNESS * dx * (1 + 1e-3)  # thin along the normal ...
    radial = np.linalg.norm(offset - signed[:, :, None] * normal[:, None, :], axis=2)
    assert radial.max() == pytest.approx(0.5 * F.CRACK_DISC_DIAMETER * dx, rel=1e-3)  # ... and 0.8 dx across
    copied_modes = np.asarray(glyphs.point_data["mode"]).reshape(n, disc.n_points)
    np.testing.assert_array_equal(copied_modes, np.repeat(modes[:, None], disc.n_points, axis=1))
    few, shown, total = F.crack_glyphs(cracks, dx, max_discs=100)  # many cracks: a subset is drawn
    assert (shown, total, few.n_points) == (100, n, 100 * disc.n_points)

    # the images: translucent intact rock, opaque damaged particles coloured by their crack damage, and the
    # crack faces in both colours; without the crack file no face colour appears, with one but no crack
    # only the legend's two swatches (a few pixels), and a particle-law frame ignores a crack file given to it
    pixels = SMALL[0] * SMALL[1]
    with F.make_renderer(crack_run, frames, window_size=SMALL) as r:
        faces = {}
        for view in F.VIEWS:
            faces[view] = _crack_pixels(r.render(mesh, view, last.time, cracks=cracks))
            assert _crack_pixels(r.render(mesh, view, last.time)) == (0, 0), view
            legend_only = _crack_pixels(r.render(F.read_frame(frames[0].path), view, 0.0,
                                                 cracks=F.read_cracks(frames[0])))
            assert max(legend_only) < 0.002 * pixels, (view, legend_only)
        # measured (200 x 200): tensile 96, 785 and 13 pixels in the front, oblique and cut views (the ligament's
        # crack is seen edge-on from the front), shear 6, 109 and 5 pixels (47 shear cracks under the head): half
        # of each sum over the views
        print("crack-face pixels (tensile, shear) per view:", faces)
        assert sum(t for t, _ in faces.values()) > 0.5 * 894
        assert sum(m for _, m in faces.values()) > 0.5 * 120
        assert r.plotter.actors["intact"].GetProperty().GetOpacity() == pytest.approx(F.PAIR_INTACT_OPACITY)
        r.render(mesh, "front", last.time, cracks=cracks)
        damaged = r.plotter.actors["damaged"]
        assert damaged.GetProperty().GetOpacity() == 1.0 and tuple(damaged.mapper.scalar_range) == (0.0, 1.0)
        assert damaged.mapper.dataset.n_points == int((np.asarray(mesh.point_data["damage"]) > 0).sum())
        # the scalar bar is titled as the run's law says (config.json damage_law), over two lines
        assert F.run_damage_field(crack_run)["damage_title"] == "crack damage"
        assert any("crack" in t and "damage" in t for t in r.plotter.scalar_bars.keys()), r.plotter.scalar_bars.keys()
    tiny_frames = F.list_frames(tiny_run)
    with F.make_renderer(tiny_run, tiny_frames, window_size=SMALL) as r:
        img = r.render(F.read_frame(tiny_frames[-1].path), "front", 0.0, cracks=cracks)
        assert _crack_pixels(img) == (0, 0) and "cracks" not in r.plotter.actors
        assert r.plotter.actors["intact"].GetProperty().GetOpacity() == 1.0

    # the CLI writes the frames and the strip of a run with cracks
    out = tmp_path / "r"
    rc = main(["render", str(crack_run), "--frames", "--strip", "--every", "6", "--size", "160x160",
               "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    chosen = F.select_frames(frames, 6)
    expected = frames[::6] + ([] if (len(frames) - 1) % 6 == 0 else [frames[-1]])
    assert chosen[-1] is frames[-1] and chosen == expected  # every 6th and the last
    cli_faces = []
    for view in F.VIEWS:
        for frame in chosen:
            assert iio.imread(F.frame_png(out, view, frame)).shape[:2] == (160, 160)
        cli_faces.append(_crack_pixels(iio.imread(F.frame_png(out, view, last))))
    # measured (160 x 160): tensile 51, 522 and 7 pixels, shear 3, 70 and 3 pixels: half of each sum
    assert sum(t for t, _ in cli_faces) > 0.5 * 580 and sum(m for _, m in cli_faces) > 0.5 * 76, cli_faces
    strip = iio.imread(out / "strip.png")  # at the run's five events (events.json)
    assert strip.shape[:2] == (3 * 160, 5 * 160)
    # the last column, the load at 30% of the peak: faces of both modes (measured: tensile 0.61% of a 160 x 160
    # panel over the three views, shear 79 pixels; half of each)
    tensile, shear = _crack_pixels(strip[:, 4 * 160:])
    assert tensile > 0.5 * 0.0061 * 160 * 160 and shear > 0.5 * 79, (tensile, shear)


# ---------------------------------------------------------------------------------- memory


def test_memory_stays_flat_over_60_renders(tiny_run):
    from gpdwarp.render.memcheck import measure

    result = measure(tiny_run, renders=60, window_size=SMALL, warmup=10)
    # measured growth here: ~0.1 MiB over 110 renders. A Plotter left open per render costs ~18 MiB each
    # (400 px) and actors piling up in one Plotter ~0.2 MiB each (900 particles), i.e. >= 10 MiB over
    # these 50 renders; 5 MiB fails both leaks and leaves room for allocator noise
    assert result["growth_mib"] < 5.0, result


# ---------------------------------------------------------------------------------- CLI


def test_cli_render_writes_frames_strip_movie_and_plots(tiny_run, tmp_path, capsys):
    import imageio.v2 as iio2
    import imageio.v3 as iio

    from gpdwarp.cli import main

    out = tmp_path / "r"
    rc = main(["render", str(tiny_run), "--every", "5", "--size", "160x160", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    frames = F.select_frames(F.list_frames(tiny_run), 5)
    assert len(frames) == 3  # 11 frames: 0, 5, 10 (10 is the last)
    for view in F.VIEWS:
        for frame in frames:
            img = iio.imread(F.frame_png(out, view, frame))
            assert img.shape[:2] == (160, 160)
    strip = iio.imread(out / "strip.png")
    assert strip.shape[:2] == (3 * 160, 5 * 160)  # one row per view, 5 frames side by side
    gif = iio.imread(out / "movie.gif", index=None)
    assert gif.shape[0] == len(frames) and gif.shape[1:3] == (160, 3 * 160)  # views side by side
    with iio2.get_reader(out / "movie.mp4") as reader:
        assert reader.count_frames() == len(frames)
    # ucs history: stress-strain, force and energy plots; no NSCB columns, so no crack-tip plot
    assert (out / "stress_strain.png").is_file() and (out / "loading_force.png").is_file()
    assert (out / "energies.png").is_file() and not (out / "crack_tip.png").exists()


def test_cli_bad_input_names_the_missing_thing(tmp_path, capsys):
    from gpdwarp.cli import main

    missing = tmp_path / "no-such-run"
    assert main(["render", str(missing)]) == 2
    assert str(missing) in capsys.readouterr().err
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["render", str(empty)]) == 2
    assert "frames.pvd" in capsys.readouterr().err
    assert main(["render", str(empty), "--plots"]) == 2
    assert "history.csv" in capsys.readouterr().err
    assert main(["render", str(empty), "--views", "front,side"]) == 2
    assert "side" in capsys.readouterr().err


def test_progress_bar_only_on_a_terminal(monkeypatch):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False, raising=False)
    assert F._progress([], 0, "render").disable
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert not F._progress([], 0, "render").disable


# ---------------------------------------------------------------------------------- plots


def test_stress_strain_marks_points_from_summary():
    strain = np.linspace(0.0, 4e-3, 401)
    stress = 30e9 * strain * np.exp(-((strain / 3e-3) ** 4))
    history = {"compressive_strain": strain, "compressive_stress": stress}
    ipk = int(np.argmax(stress))
    summary = {"crack_initiation_stress": 0.5 * stress[ipk], "peak_stress": stress[ipk], "peak_strain": strain[ipk],
               "coalescence_stress": 0.8 * stress[ipk], "coalescence_strain": 3.4e-3}
    fig = P.stress_strain(history, summary)
    marks = {ln.get_color(): (ln.get_xdata()[0], ln.get_ydata()[0]) for ln in fig.axes[0].lines[1:]}
    assert set(marks) == {"red", "green", "blue"}  # the paper's colours
    # axes in % and MPa; crack initiation placed on the rising branch where the curve reaches its stress
    # (linear interpolation on a 1e-5 strain grid: 1e-3 % is one grid step)
    assert marks["green"] == pytest.approx((strain[ipk] * 100, stress[ipk] / 1e6))
    assert marks["blue"] == pytest.approx((0.34, 0.8 * stress[ipk] / 1e6))
    e_init = strain[np.argmax(stress >= 0.5 * stress[ipk])] * 100
    assert marks["red"][0] == pytest.approx(e_init, abs=1e-3) and marks["red"][0] < marks["green"][0]
    # keys absent or null: the curve only
    for partial in ({}, {"peak_stress": None, "peak_strain": None, "crack_initiation_stress": None}):
        assert len(P.stress_strain(history, partial).axes[0].lines) == 1


def test_power_law_fit_and_paper_points(tmp_path):
    rates = np.array([1.0, 10.0, 100.0, 1000.0])
    a, n = P.fit_power_law(rates, 0.9 * rates**0.12)
    assert (a, n) == (pytest.approx(0.9, rel=1e-12), pytest.approx(0.12, rel=1e-12))  # exact data: exact fit
    assert P.PAPER_STRAIN_RATES[0] == pytest.approx(1.0) and P.PAPER_STRAIN_RATES[-1] == pytest.approx(40 / 0.06)
    assert len(P.PAPER_SPEEDS) == len(P.PAPER_DIF) == 9
    fig, coeffs = P.dif_vs_strain_rate(path=tmp_path / "dif.png")
    assert (tmp_path / "dif.png").is_file()
    # the paper's DIF rises with rate; a rising power law with DIF ~ 1 near 1/s fits it
    assert coeffs[1] > 0 and 0.8 < coeffs[0] < 1.2
    fig, own = P.dif_vs_strain_rate(rates, 0.9 * rates**0.12)
    assert own == (pytest.approx(0.9), pytest.approx(0.12))  # the fit is to the points given


def test_fragment_and_nscb_plots(tmp_path):
    fig = P.fragment_counts(["0.06 m/s", "2 m/s", "40 m/s"], [3, 12, 57])
    assert [p.get_height() for p in fig.axes[0].patches] == [3, 12, 57]
    with pytest.raises(ValueError):
        P.fragment_counts(["a"], [1, 2])
    # an NSCB-like history.csv: crack columns present -> crack-tip and force plots; no stress-strain
    t = np.linspace(0.0, 100e-6, 50)
    cols = {"time": t, "step": np.arange(50.0), "crack_tip_position": np.clip(t - 2e-5, 0, None) * 1e3,
            "crack_speed": np.where(t > 2e-5, 1e3, 0.0), "head_force": 1e4 * t / t[-1],
            "support_force": 9e3 * t / t[-1]}
    lines = [",".join(cols)] + [",".join(repr(float(cols[c][i])) for c in cols) for i in range(50)]
    (tmp_path / "history.csv").write_text("\n".join(lines) + "\n")
    written = {p.name for p in P.plots_for_run(tmp_path, tmp_path / "plots")}
    assert written == {"crack_tip.png", "loading_force.png"}
    assert P.crack_tip(t, cols["crack_tip_position"]).axes[0].get_ylabel() == "crack-tip position [mm]"


def test_run_with_render_flag_renders_the_run_directory(tmp_path):
    """`gpdwarp run ... --render` leaves the same outputs `gpdwarp render` makes (strip, movie, plots)."""
    import subprocess
    import sys

    out = tmp_path / "rendered"
    subprocess.run([sys.executable, "-m", "gpdwarp", "run", "ucs-elastic", "--set", "dx=0.005", "--set", "strain_end=0.0001",
                    "--set", "ramp_time=1e-5", "--out", str(out), "--quiet", "--render", "--frame-every", "5e-5"],
                   check=True, timeout=600)
    rendered = out / "render"
    assert (rendered / "strip.png").stat().st_size > 0
    assert (rendered / "movie.mp4").stat().st_size > 0
    assert len(list(rendered.glob("front_frame_*.png"))) >= 2


def test_follow_renders_frames_while_the_run_is_still_running(tiny_run, tmp_path):
    """`gpdwarp render RUN --follow` renders frames listed while summary.json still says "running",
    keeps waiting while it does, and finishes (movie, strip, plots) once the run has ended."""
    import json
    import shutil
    import subprocess
    import sys
    import time

    run = tmp_path / "live"
    shutil.copytree(tiny_run, run, ignore=shutil.ignore_patterns("render"))
    final = (run / "summary.json").read_text()
    (run / "summary.json").write_text(json.dumps({"status": "running"}))
    n_frames = len(F.list_frames(run))
    proc = subprocess.Popen([sys.executable, "-m", "gpdwarp", "render", str(run), "--follow", "--views", "front",
                             "--size", "96x96", "--follow-since", "0"])
    try:
        deadline = time.time() + 300
        while len(list((run / "render").glob("front_frame_*.png"))) < n_frames and time.time() < deadline:
            assert proc.poll() is None, "the follower stopped while the run was still running"
            time.sleep(0.5)
        assert len(list((run / "render").glob("front_frame_*.png"))) == n_frames
        time.sleep(2.0)
        assert proc.poll() is None, "the follower must keep waiting while summary.json says running"
        assert not (run / "render" / "movie.mp4").exists()
        (run / "summary.json").write_text(final)  # the run ends
        assert proc.wait(timeout=300) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    assert (run / "render" / "movie.mp4").stat().st_size > 0
    assert (run / "render" / "strip.png").stat().st_size > 0


def test_the_rock_colour_range_is_the_materials_strengths():
    """`--clim rock` (and the ucs scene's default): (-sigma_t, sqrt(s) sigma_c), the Hoek-Brown uniaxial
    strengths of a particle of Weibull-scale strength. For the Table 1 values
    (sigma_c = 200 MPa, m = 25, s = 0.86) PHYSICS.md s.3 gives 6.871 and 185.47 MPa; 1e-3
    relative covers the rounding of the quoted values."""
    import json
    import tempfile
    from pathlib import Path

    from gpdwarp.render.frames import material_stress_limits

    with tempfile.TemporaryDirectory() as d:
        (Path(d) / "config.json").write_text(json.dumps({"material": {"sigma_c": 200e6, "hb_m": 25.0, "hb_s": 0.86}}))
        lo, hi = material_stress_limits(Path(d))
    assert lo == pytest.approx(-6.871, rel=1e-3)
    assert hi == pytest.approx(185.47, rel=1e-3)


def test_follow_stops_when_the_run_process_is_gone(tiny_run, tmp_path):
    """A run killed outright leaves summary.json at "running": the follower must not wait forever
    but stop once the run's process (--follow-pid) no longer exists, with what was recorded."""
    import json
    import shutil
    import subprocess
    import sys

    run = tmp_path / "killed"
    shutil.copytree(tiny_run, run, ignore=shutil.ignore_patterns("render"))
    (run / "summary.json").write_text(json.dumps({"status": "running"}))
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()  # its pid no longer names a live process
    proc = subprocess.run([sys.executable, "-m", "gpdwarp", "render", str(run), "--follow", "--views", "front",
                           "--size", "96x96", "--follow-pid", str(gone.pid)], timeout=300)
    assert proc.returncode == 0
    assert len(list((run / "render").glob("front_frame_*.png"))) == len(F.list_frames(run))
    assert (run / "render" / "movie.mp4").stat().st_size > 0


# ------------------------------------------------------------------------ what the pictures say (issue 38)


def small_ucs_run(path, **params):
    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios import get_scene

    Run(get_scene("ucs")({"dx": 0.005, "speed": 20.0, **params}), path, device="cpu", quiet=True).execute()
    return path


def test_two_runs_of_a_scene_share_their_colour_range_by_default(tmp_path):
    """The stress colours are the scene's range for its rock, not each run's own percentiles: two ucs runs of
    other speeds and seeds render with the same range, -UTS to UCS of the paper's marble (-6.871, 185.47 MPa,
    PHYSICS.md s.3; 1e-3 relative for the quoted values' rounding), and say so in the label; `--clim auto`
    gives each run its own."""
    a = small_ucs_run(tmp_path / "a")
    b = small_ucs_run(tmp_path / "b", speed=2.0, seed=7, strain_cap=2.0e-3)
    ranges, autos = [], []
    for run in (a, b):
        frames = F.list_frames(run)
        with F.make_renderer(run, frames, window_size=SMALL) as r:
            ranges.append(r.clim)
            r.render(F.read_frame(frames[-1].path), "front", frames[-1].time)
            assert "colour range: the rock's UTS to UCS" in r.last_label
        autos.append(F.colour_range(run, frames, "auto")[0])
    assert ranges[0] == ranges[1]
    assert ranges[0][0] == pytest.approx(-6.871, rel=1e-3) and ranges[0][1] == pytest.approx(185.47, rel=1e-3)
    assert autos[0] != autos[1]


def test_the_label_names_its_counts_and_the_scale_bar_measures_millimetres(crack_run):
    """The label says what each count is ("failed (damage > 0)", "cracked (damage >= 0.5)") and its numbers are
    the frame's; the scale bar's black bar is a round length in mm at the view's scale (a parallel projection:
    pixels per metre = height / (2 x parallel scale)): its length in pixels is found in the image to 1 pixel
    (PIL's rectangles include both ends)."""
    frames = F.list_frames(crack_run)
    mesh = F.read_frame(frames[-1].path)
    with F.make_renderer(crack_run, frames, window_size=(400, 400)) as r:
        img = r.render(mesh, "front", frames[-1].time, cracks=F.read_cracks(frames[-1]))
        d = np.asarray(mesh.point_data["damage"])
        assert f"failed (damage > 0): {int((d > 0).sum())} of {len(d)}" in r.last_label
        assert f"cracked (damage >= 0.5): {int((d >= 0.5).sum())}" in r.last_label
        ppm = r.pixels_per_metre("front")
    h, w = img.shape[:2]
    y0 = int(h - 0.05 * h)
    dark = np.flatnonzero(img[y0 - 1, : w // 2].max(axis=1) < 40)
    length_px = dark.max() - dark.min()
    mm = length_px / ppm * 1.0e3
    assert any(abs(mm - v) <= 1.01 / ppm * 1.0e3 for v in (1, 2, 5, 10, 20, 50)), mm


def test_the_nscb_notch_is_drawn_as_its_outline(crack_run):
    """config.json records the notch as the lattice cuts it (Scene.outlines: a box 1 x 5 mm at dx 2.5 mm, here
    2.5 x 5 mm, through the thickness); the render draws its edges: with the outline the front view has
    black pixels along the notch's sides that it has not without it."""
    outlines = F.run_outlines(crack_run)
    assert [o["name"] for o in outlines] == ["notch"]
    pts = outlines[0]["points"]
    assert pts[:, 1].min() == pytest.approx(0.0, abs=1e-12) and pts[:, 1].max() == pytest.approx(0.005, abs=1e-9)
    frames = F.list_frames(crack_run)
    mesh = F.read_frame(frames[0].path)
    images = []
    for with_outline in (True, False):
        with F.make_renderer(crack_run, frames, window_size=(400, 400)) as r:
            if not with_outline:
                r.outlines = []
            images.append(r.render(mesh, "front", frames[0].time))
    black = [np.count_nonzero(img.max(axis=2) < 30) for img in images]
    assert black[0] > black[1] + 50, black


def test_render_time_or_frame_renders_one_frame(tiny_run, tmp_path, capsys):
    from gpdwarp.render.cli import main

    frames = F.list_frames(tiny_run)
    assert main([str(tiny_run), "--time", f"{frames[3].time * 1e6:.4f}us", "--views", "front,cut", "--size",
                 "160x160", "--out", str(tmp_path / "t")]) == 0
    assert sorted(p.name for p in (tmp_path / "t").iterdir()) == [f"cut_{frames[3].stem}.png",
                                                                  f"front_{frames[3].stem}.png"]
    assert main([str(tiny_run), "--frame", "-1", "--views", "front", "--size", "160x160", "--out",
                 str(tmp_path / "f")]) == 0
    assert [p.name for p in (tmp_path / "f").iterdir()] == [f"front_{frames[-1].stem}.png"]
    assert main([str(tiny_run), "--frame", str(len(frames)), "--out", str(tmp_path / "x")]) == 2
    assert "--frame" in capsys.readouterr().err


def test_energies_png_draws_every_ledger_term_and_closes_on_the_work():
    """make run's case (ucs, 2 m/s, omega 20, dx 2 mm): the terms energies.png stacks (every held and dissipated
    term of the ledger, config.json's `ledger`) sum, at every record, to the work put in plus the re-forming
    energy within the ledger's own error, which history.csv reports (energy_excess; +0.08% of the work at
    most, measured); so the plot closes as the ledger does: within 0.1% of the work at the end."""
    import json
    import tempfile
    from pathlib import Path

    from gpdwarp.run.runner import Run
    from gpdwarp.scenarios import get_scene

    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "run"
        Run(get_scene("ucs")({"speed": 2.0, "omega": 20.0}), out, device="cpu", quiet=True,
            frame_interval=1.0).execute()
        history = P.load_history(out)
        ledger = json.loads((out / "config.json").read_text())["ledger"]
        P.energies(history, Path(d) / "energies.png", ledger=ledger)
    led = P.ledger_terms(history, ledger)
    drawn = sum(v for _, v in led["terms"])
    work = float(np.max(led["supplied"]))
    np.testing.assert_allclose(drawn - led["supplied"] - led["reform"], history["energy_excess"], rtol=0,
                               atol=1e-9 * work)
    assert {"damage_dissipation", "friction_dissipation", "hourglass_dissipation"} <= {n for n, _ in led["terms"]}
    assert abs(drawn[-1] - led["supplied"][-1] - led["reform"][-1]) <= 1.0e-3 * work
