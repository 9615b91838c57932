"""brazilian: the Brazilian disc test (the ISRM suggested method for the tensile strength of rock, 1978).

A disc (default D 50 mm, t 25 mm, t / D = 0.5) loaded across its diameter (y) by two flat rigid platens, or by
the ISRM's curved jaws of radius 1.5 R (`loading = jaws`), closing at `speed` (each at half of it, after a
ramp). Slow: the default 0.3 m/s loads the disc over about 50 of its wave transits to the peak. The run stops
once the disc has split (two pieces of at least SPLIT_SHARE of it) and settle_time has passed, or once the load
has fallen below stop_ratio of its peak, or at time_cap. Summary: the peak load P, sigma_t = 2 P / (pi D t), the
contact width the lattice's disc has at half the peak load, the elastic centre stresses there against Hondros's
for that width, the 3D Hoek-Brown criterion's centre strength for it, where the first failures lie and their
mode, and the pieces.
"""

import numpy as np

from gpdwarp.core.params import Param, ParameterError
from gpdwarp.parts.brazilian import centre_strength, disc_between_platens, hondros_centre, scaled_strength
from gpdwarp.parts.fracture import FractureProbe
from gpdwarp.run.scene import (FAULT_LAW_OPTIONS, Scene, check_across, check_law_options, fault_law_params,
                               particle_strengths, placement_of, placement_params, register, release_time_param,
                               strength_params)

LAW_OPTIONS = ("release_time", *FAULT_LAW_OPTIONS)
# the disc has split once two fragments hold at least this share of its mass each (a chip at a platen is not the
# split; halves are 40-50% each)
SPLIT_SHARE = 0.10
# the first failures: this share of the particles, the first to fail
FIRST_SHARE = 0.01
# settle_time's default per metre of diameter [s/m]: the 20 us the 50 mm disc runs on past its split (1.5 transits of
# the default marble's P wave across it), so that every size runs the same number of transits past its split (at a
# fixed 20 us a 400 mm disc ended 22% failed and one piece, at 160 us 51% in two: docs/brazilian.md)
SETTLE_TIME_PER_DIAMETER = 20.0e-6 / 0.05


@register
class Brazilian(Scene):
    name = "brazilian"
    event_load_key = "load"
    description = "the Brazilian disc (ISRM), loaded across a diameter by flat platens or curved jaws: tensile strength"
    params = {
        "dx": Param(2.5e-3, "m", "particle spacing", low=0.25e-3, high=0.02),
        "diameter": Param(0.05, "m", "disc diameter D", low=0.005, high=2.0),
        "thickness": Param(0.025, "m", "disc thickness t (ISRM: about D / 2)", low=0.002, high=1.0),
        "loading": Param("platens", "", "platens: flat rigid platens; jaws: the ISRM's curved jaws of radius 1.5 R",
                         kind=str, choices=("platens", "jaws")),
        "contact": Param("lattice", "", "jaws: what presses them, lattice: the staircase's outermost particles; "
                         "outline: the disc's circle, each surface particle over its share of it", kind=str,
                         choices=("lattice", "outline")),
        "cushion_modulus": Param(None, "Pa", "jaws: a cushion between each jaw and the disc (a strip of cardboard or "
                                 "plywood), its modulus through its thickness; none = no cushion", low=0.0,
                                 high=1.0e12, low_open=True, optional=True),
        "cushion_thickness": Param(None, "m", "jaws: the cushion's thickness (with cushion_modulus)", low=0.0,
                                   high=0.01, low_open=True, optional=True),
        "faces": Param("free", "", "the disc's two faces: free, or held by fixed free-slip planes (a thin slice then "
                       "stands for the middle of a thick disc, in plane strain)", kind=str, choices=("free", "held")),
        "speed": Param(0.3, "m/s", "the platens' closing speed (each at half of it)", low=0.0, high=50.0,
                       low_open=True),
        "ramp_time": Param(20.0e-6, "s", "the platens' speed ramp from rest", low=0.0, high=1.0e-2),
        **strength_params(),
        "release_time": release_time_param(),
        **fault_law_params(),
        "time_cap": Param(1.0e-3, "s", "simulated time at which the run stops at the latest", low=0.0, high=1.0,
                          low_open=True),
        "stop_ratio": Param(0.3, "-", "stop once the load < stop_ratio x its peak, after the peak, for settle_time",
                            low=0.0, high=1.0),
        "settle_time": Param(None, "s", "run on for this long after the split (or the load's fall); none = 20 us per "
                             "50 mm of diameter (the same wave transits at every size)", low=0.0, high=1.0e-2,
                             optional=True),
        **placement_params("y"),
    }

    def check(self):
        check_law_options(self.p, LAW_OPTIONS)
        check_across(self.p, ("diameter", "thickness"))
        p = self.p
        if (p["cushion_modulus"] is None) != (p["cushion_thickness"] is None):
            raise ParameterError(f"parameter 'cushion_modulus' = {p['cushion_modulus']} and 'cushion_thickness' = "
                                 f"{p['cushion_thickness']} are not accepted: set both (a cushion) or neither")
        if p["loading"] != "jaws" and (p["contact"] != "lattice" or p["cushion_modulus"] is not None):
            raise ParameterError(f"parameter 'contact' = {p['contact']} and a cushion (cushion_modulus) are not accepted "
                                 f"with loading = {p['loading']}: loading = jaws (the flat platens press the lattice's "
                                 "top and bottom rows)")

    @property
    def cushion(self) -> float | None:
        """The cushion's stiffness per area [Pa/m], modulus / thickness, or None."""
        p = self.p
        return None if p["cushion_modulus"] is None else p["cushion_modulus"] / p["cushion_thickness"]

    @property
    def settle_time(self) -> float:
        """How long the run goes on past the split or the load's fall [s]: the parameter, else SETTLE_TIME_PER_DIAMETER
        x D."""
        given = self.p["settle_time"]
        return SETTLE_TIME_PER_DIAMETER * self.p["diameter"] if given is None else given

    @property
    def duration(self):
        return self.p["time_cap"]

    @property
    def record_interval(self):
        return max(1.0e-7, min(1.0e-6, self.p["diameter"] / self.material.p_wave_speed / 10.0))

    @property
    def frame_interval(self):
        return 20.0 * self.record_interval

    def colour_range(self, material):
        """-UTS to 5 UTS, as the NSCB's: the disc's stresses are of the order of its tensile strength."""
        uts = material.uniaxial_tensile_strength / 1.0e6
        return {"limits": [-uts, 5.0 * uts], "note": "-UTS to 5 UTS of the rock"}

    def build(self, device):
        p = self.p
        builder, positions, self.probe = disc_between_platens(
            p["diameter"], p["thickness"], p["dx"], p["speed"], p["ramp_time"], jaws=p["loading"] == "jaws",
            material=self.material, placement=placement_of(p, "y"), outline=p["contact"] == "outline",
            cushion=self.cushion, faces_held=p["faces"] == "held")
        self.weibull_scale, sigma_c = particle_strengths(p, self.material, builder.particle_count)
        model = builder.finalize(device, sigma_c=sigma_c)
        self.fracture = FractureProbe(model, fragment_interval=float("inf"), damage_law=p["damage_law"],
                                      loss_ratio=p["stop_ratio"])
        native = placement_of(p, "y").native_points(model.reference_positions_host)
        self.radius_from_centre = np.hypot(native[:, 0], native[:, 1])
        self.off_diameter = np.abs(native[:, 0])
        return model, {"damage": True, "damage_law": p["damage_law"], **check_law_options(p, LAW_OPTIONS)}

    def outlines(self, model):
        return []

    def measure(self, model, host, time):
        self._host = host
        row = self.probe.measure(model, host, time)
        row.update(self.fracture.measure(host, time, load=row["load"]))
        fragments = self.fracture.fragments(host)
        row["fragments"] = float(fragments["count"])
        total = float(np.sum(model.particle_mass_host, dtype=np.float64))
        row["split_pieces"] = float(sum(m >= SPLIT_SHARE * total for m in fragments["masses"]))
        return row

    def done(self, history):
        now = history[-1]
        split = [r["time"] for r in history if r["split_pieces"] >= 2]
        settle = self.settle_time
        if split and now["time"] >= split[0] + settle:
            return True
        peak = max(r["load"] for r in history)
        low = [r for r in history if r["time"] >= now["time"] - settle]
        return (peak > 0.0 and now["damaged_fraction"] > 0.0 and history[0]["time"] < low[0]["time"]
                and all(r["load"] < self.p["stop_ratio"] * peak for r in low))

    def summarize(self, history, model):
        p, host = self.p, self._host
        loads = np.array([r["load"] for r in history])
        k = int(np.argmax(loads))
        peak = float(loads[k])
        out = {"peak_load": peak, "peak_time": history[k]["time"],
               "tensile_strength": 2.0 * peak / (np.pi * p["diameter"] * p["thickness"])}
        # the elastic state at half the peak load, before it (the first row at or above it); none before a load
        half = next((r for r in history[: k + 1] if r["load"] >= 0.5 * peak), history[k])
        width = half["contact_width"]
        out.update(contact_width=width, contact_width_share=width / p["diameter"],
                   centre_stress_across_at_half_peak=half["centre_stress_across"],
                   centre_compressive_stress_along_at_half_peak=half["centre_compressive_stress_along"])
        if peak > 0.0 and width > 0.0:
            tx, cy = hondros_centre(half["splitting_stress"], width, p["diameter"])
            out.update(hondros_centre_stress_across=tx, hondros_centre_compressive_stress_along=cy,
                       hondros_across_error=half["centre_stress_across"] / tx - 1.0,
                       hondros_along_error=half["centre_compressive_stress_along"] / cy - 1.0,
                       centre_strength=centre_strength(self.material, width, p["diameter"]),
                       centre_strength_lattice=half["splitting_stress"] * scaled_strength(self.material, (
                           half["centre_compressive_stress_along"], -half["centre_stress_through"],
                           -half["centre_stress_across"])))
            out["tensile_strength_over_centre_strength"] = out["tensile_strength"] / out["centre_strength"]
        # the first failures: where and in which mode
        code, when = host["particle_damage"], host["particle_damage_time"]
        failed = np.flatnonzero(code != 0)
        radius = 0.5 * p["diameter"]
        if failed.size:
            order = failed[np.argsort(when[failed], kind="stable")]
            first = order[: max(1, int(round(FIRST_SHARE * model.particle_count)))]
            out.update(first_damage_time=float(when[order[0]]),
                       first_damage_distance_from_centre=float(self.radius_from_centre[order[0]]),
                       first_failures=len(first),
                       first_failures_near_diameter=float(np.mean(self.off_diameter[first] <= 0.2 * radius)),
                       first_failures_tensile=float(np.mean(code[first] == 1)),
                       first_failures_mean_distance_from_centre=float(np.mean(self.radius_from_centre[first])))
            damaged = code != 0
            out["damage_near_diameter"] = float(np.mean(self.off_diameter[damaged] <= 0.2 * radius))
        final = self.fracture.fragments(host)
        split = [r["time"] for r in history if r["split_pieces"] >= 2]
        out.update(fragments=final["count"], fragment_volumes=final["volumes"], split_time=split[0] if split else None,
                   damaged_fraction=history[-1]["damaged_fraction"], seed=p["seed"], weibull_scale=self.weibull_scale,
                   loading=p["loading"], **self.fracture.pieces_summary(host))
        if p["loading"] == "jaws":
            out.update(jaw_contact=p["contact"], cushion_stiffness=self.cushion)
        return out
