"""Scene interface and registry. A scene names its specimen, loading, material and physics."""

from __future__ import annotations

from gpdwarp.core.geometry import AXIS_NAMES, Placement
from gpdwarp.core.heterogeneity import STRENGTH_SCALINGS, weibull_scale, weibull_strength
from gpdwarp.core.laws import DAMAGE_LAWS, DEFAULT_DAMAGE_LAW, law_class
from gpdwarp.core.laws.fault import BAND_WIDTHS
from gpdwarp.core.params import Param, ParameterError, resolve
from gpdwarp.core.rocks import DEFAULT_ROCK, ROCK_PARAMS, rock_material

# a scene can sit anywhere within this distance of the coordinate origin [m]
PLACEMENT_REACH = 1.0e4

SCENES: dict[str, type["Scene"]] = {}


def register(cls):
    SCENES[cls.name] = cls
    return cls


def scene_class(name: str) -> type["Scene"]:
    """The registered scene `name` (the shipped ones register when gpdwarp is imported:
    gpdwarp/__init__.py imports gpdwarp.scenarios); ParameterError naming the known ones."""
    if name not in SCENES:
        import difflib

        close = difflib.get_close_matches(name, list(SCENES), n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise ParameterError(f"unknown scene '{name}'{hint} (known: {', '.join(sorted(SCENES))})")
    return SCENES[name]


def placement_params(native_axis: str | None = None) -> dict[str, Param]:
    """Parameters that place a scene: its origin, and the axis its load acts along if it has one
    (`native_axis`, the scene's own; the scene is turned by a cyclic permutation of the axes)."""
    params = {f"origin_{c}": Param(0.0, "m", f"{c} of the scene's origin (where its native (0, 0, 0) sits)",
                                   low=-PLACEMENT_REACH, high=PLACEMENT_REACH) for c in AXIS_NAMES}
    if native_axis is not None:
        params["load_axis"] = Param(native_axis, "", "the axis the load acts along", kind=str,
                                    choices=tuple(AXIS_NAMES))
    return params


def release_time_param() -> Param:
    """A scene's `release_time`: the damage law's option of that name (the particle and fault laws)."""
    return Param(None, "s", "time over which a failure releases its load; none = the law's own (particle: dx / c_R, "
                 "fault: dx / c_R as well; docs/fracture.md)", low=0.0, high=1.0e-3, optional=True)


def fault_law_params() -> dict:
    """A scene's parameters that are options of the fault law (gpdwarp/core/laws/fault.py): `release`, `mode_rule`,
    `band_width`."""
    return {
        "release": Param(None, "", "fault law: how a crack takes its cohesion: band (a tensile crack by its opening, "
                         "G_I per crack area over one particle; a shear crack linearly) or linear (over release_time, "
                         "no fracture energy); none = the law's own, band (docs/fracture.md)",
                         kind=str, choices=("band", "linear"), optional=True),
        "mode_rule": Param(None, "", "fault law: which failures crack in tension: griffith (in Griffith's regime) or "
                           "strength (also where the tension at failure reaches the tensile strength: a Brazilian "
                           "disc's diameter); none = the law's own, griffith (docs/fracture.md, \"The mode in tension\")",
                           kind=str, choices=("griffith", "strength"), optional=True),
        "band_width": Param(None, "dx", "fault law: the crack band's width h in particle spacings (a tensile crack's "
                            "opening smeared over h, G_I per band particle's crack area); none = the law's own "
                            "(docs/fracture.md, \"What a crack dissipates\")", low=BAND_WIDTHS[0], high=BAND_WIDTHS[1],
                            optional=True),
    }


FAULT_LAW_OPTIONS = ("release", "mode_rule", "band_width")

# Parameters and values a run directory may hold that today's gpdwarp no longer has: (the values that
# behave as today's code does, the commit that still runs the others). A run written with one of those
# values resumes at that commit only (Run.resume).
RETIRED_PARAMS = {
    "crack_tracking": ((None, False), "7b80063"),
    "discrete_bands": ((None, False), "2a62c33"),
    "release_open": ((None, True), "2a62c33"),
    "reform_cap": ((None, True), "2a62c33"),
    "release": ((None, "band", "linear"), "2a62c33"),
}


def retired_value(name: str, value) -> str | None:
    """The commit to run a parameter value from that today's gpdwarp no longer accepts (RETIRED_PARAMS), or None."""
    accepted, commit = RETIRED_PARAMS.get(name, ((value,), None))
    return None if value in accepted else commit


# the shortest rise of a load (a bar's pulse, a cell's pressure) accepted, in time steps: a load that rises within a
# few steps is an impact, whose work the ledger's trapezoid over a step misses by O(1) (measured: a 1 us pressure
# rise at dx 10 mm created 0.012 J in the first step; a 1 us pulse into Berea sandstone at dx 5 mm, 0.002 J)
MIN_RISE_STEPS = 20


def check_rise(p: dict, name: str, material, what: str) -> None:
    """ParameterError if parameter `name` (a rise time [s], none for the scene's rule) is shorter than
    MIN_RISE_STEPS stable time steps of this rock at this dx."""
    from gpdwarp.core.solver import CFL_FACTOR

    shortest = MIN_RISE_STEPS * CFL_FACTOR * p["dx"] / material.p_wave_speed
    if p[name] is not None and p[name] < shortest:
        raise ParameterError(f"parameter '{name}' = {p[name]:g} s is shorter than {MIN_RISE_STEPS} time steps of this "
                             f"rock at dx = {p['dx']:g} m: accepted is {name} >= {shortest:.3g} s (or none: {what})")


def strength_params() -> dict[str, Param]:
    """The parameters of a fracture scene's heterogeneous rock and its damage law: omega, seed, strength_scaling,
    damage_law."""
    return {
        "omega": Param(20.0, "-", "Weibull shape (homogeneity index); none = homogeneous", low=0.0, low_open=True,
                       high=1.0e3, optional=True),
        "seed": Param(1, "", "seed of the Weibull draw", kind=int, low=0, high=2**63 - 1),
        "strength_scaling": Param(None, "", "Weibull scale per particle: none (the paper's) or volume "
                                  "(weakest-link, gpdwarp/core/heterogeneity.py)", kind=str, choices=STRENGTH_SCALINGS,
                                  optional=True),
        "damage_law": Param(DEFAULT_DAMAGE_LAW, "", "what a failure does (docs/fracture.md)", kind=str,
                            choices=DAMAGE_LAWS),
    }


def particle_strengths(p: dict, material, count: int):
    """(the Weibull scale [Pa], each particle's sigma_c [Pa]) of `count` particles of a scene's resolved
    parameters `p` (strength_params, dx) and rock."""
    scale = weibull_scale(material.sigma_c, p["omega"], p["strength_scaling"] or "none", p["dx"] ** 3,
                          material.weibull_reference_volume)
    return scale, weibull_strength(count, p["omega"], scale, p["seed"])


def check_across(p: dict, names) -> None:
    """ParameterError unless each size parameter in `names` holds MIN_ACROSS particles of the spacing dx (fewer
    leave the corrected gradient no interior), naming the parameter and both bounds it could meet."""
    from gpdwarp.parts.uniaxial import MIN_ACROSS

    for name in names:
        if p[name] / p["dx"] < MIN_ACROSS * (1.0 - 1e-12):
            raise ParameterError(f"parameter '{name}' = {p[name]:g} m is less than {MIN_ACROSS} particles of dx = "
                                 f"{p['dx']:g} m: accepted is {name} >= {MIN_ACROSS * p['dx']:g} m at this dx (or dx "
                                 f"<= {p[name] / MIN_ACROSS:.4g} m)")


def check_law_options(p: dict, names) -> dict:
    """The scene parameters `names` that are options of damage laws, as the solver's options; ParameterError
    where one is set (not none or false) for a law that does not have it, naming the laws that do."""
    law = law_class(p["damage_law"])
    for name in names:
        value = p[name]
        if value not in (None, False) and name not in law.options:
            having = ", ".join(n for n in DAMAGE_LAWS if name in law_class(n).options)
            raise ParameterError(f"parameter '{name}' = {value!r} is not accepted with damage_law = {p['damage_law']}: "
                                 f"it is an option of the laws {having}")
    return {name: p[name] for name in names}


def placement_of(p: dict, native_axis: str | None = None) -> Placement:
    """The geometry.Placement of a scene's resolved parameters `p` (see placement_params)."""
    origin = tuple(p[f"origin_{c}"] for c in AXIS_NAMES)
    if native_axis is None:
        return Placement(origin)
    return Placement.onto(native_axis, p["load_axis"], origin)


class Scene:
    """Base class: subclasses set `name`, `description`, `params` and implement the hooks.

    Hooks:
        build(device) -> (model, solver_options): the Model and GPDSolver keyword arguments.
        measure(model, host, time) -> dict: one history row from host copies of the state arrays.
        done(history) -> bool: the scene's question is answered; the run may stop.
        summarize(history, model) -> dict: figures for summary.json.
    """

    name = ""
    description = ""
    params: dict[str, Param] = {}
    # default time between history rows and between frames [s]; scenes override
    record_interval = 1.0e-6
    frame_interval = 50.0e-6
    # the history row's load whose events (first failure, initiation, peak, its fall to 70% and 30%) get a
    # frame each (gpdwarp/parts/fracture.py RunEvents); None: no events
    event_load_key: str | None = None

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        # every scene takes the rock's constants (gpdwarp/core/rocks.py)
        cls.params = {**cls.params, **{k: v for k, v in ROCK_PARAMS.items() if k not in cls.params}}

    def __init__(self, overrides: dict | None = None):
        self.p = resolve(self.params, overrides or {}, self.name)
        # lines a run prints under its banner (and validate with it): what the parameters did that a user may
        # not expect (a lattice that changes the specimen's size, a rock constant that gave way, ...); added to
        # by check() and build()
        self.notes: list[str] = []
        # the run's rock (the named rock with the constants set on top: gpdwarp/core/rocks.py)
        given = [k for k in ROCK_PARAMS if k != "rock" and self.p.get(k) is not None]
        self.rock_name = (self.p.get("rock") or DEFAULT_ROCK) + (f" with {', '.join(given)} set" if given else "")
        self.material, notes = rock_material(self.p)
        self.notes += notes
        self.check()

    def check(self) -> None:
        """Cross-parameter checks; raise ParameterError."""

    @property
    def duration(self) -> float:
        """Cap on simulated time [s]."""
        raise NotImplementedError

    def build(self, device):
        raise NotImplementedError

    def measure(self, model, host: dict, time: float) -> dict:
        return {}

    def done(self, history: list[dict]) -> bool:
        return False

    def summarize(self, history: list[dict], model) -> dict:
        return {}

    def colour_range(self, material) -> dict:
        """The axial-stress colour range [MPa] the renders use by default for this scene, and the words that
        say what it is (config.json records it, so that runs of one scene and rock share their colours):
        {"limits": [lo, hi], "note": ...}. Default: the rock's uniaxial tensile to compressive strength
        (compression positive), where a particle of the Weibull scale fails in uniaxial stress."""
        return {"limits": [-material.uniaxial_tensile_strength / 1.0e6, material.uniaxial_compressive_strength / 1.0e6],
                "note": "the rock's UTS to UCS"}

    def outlines(self, model) -> list[dict]:
        """What a picture should show that the particles do not (a notch, a flaw, layers that never fail), as
        [{"name", "label", "segments": [[p, q], ...]}], the segments' ends [m] in the run's (placed) frame;
        config.json records them and the renders draw them as lines. Default: none."""
        return []

    def fragment_ids(self, model, host: dict):
        """Per-particle fragment label for frames, or None when the scene has no fracture."""
        return None
