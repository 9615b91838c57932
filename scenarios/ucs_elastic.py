"""ucs-elastic: uniaxial compression of the paper's 60 x 50 x 20 mm prism, elastic only.

Measures Young's modulus and Poisson's ratio with mid-height strain gauges; they must
come back as the input E and nu (verification of the core engine). The modulus from
platen travel (youngs_modulus_nominal) also carries the platen and end-zone compliance.
"""

from gpdwarp.geometry import cuboid
from gpdwarp.material import Material
from gpdwarp.model import ModelBuilder
from gpdwarp.params import Param
from gpdwarp.scene import Scene, register
from gpdwarp.uniaxial import UniaxialProbe, add_platens, fit_elastic_constants

WIDTH, HEIGHT, THICKNESS = 0.050, 0.060, 0.020  # x, y (load axis), z [m]
AXIS = 1


@register
class UCSElastic(Scene):
    name = "ucs-elastic"
    description = "elastic uniaxial compression of the 60 x 50 x 20 mm prism; measures E and nu"
    params = {
        "dx": Param(2.0e-3, "m", "particle spacing", low=0.25e-3, high=10.0e-3),
        "speed": Param(0.06, "m/s", "platen speed (strain rate = speed / 0.06 m)", low=0.0, high=100.0, low_open=True),
        "strain_end": Param(4.0e-4, "-", "nominal strain at which the run stops", low=0.0, high=5.0e-3, low_open=True),
        "ramp_time": Param(100.0e-6, "s", "platen speed ramp from rest", low=0.0, high=1.0e-2),
    }
    record_interval = 1.0e-6

    def check(self):
        from gpdwarp.params import ParameterError

        if THICKNESS / self.p["dx"] < 3:
            raise ParameterError(f"parameter 'dx' = {self.p['dx']} leaves fewer than 3 particles across the 20 mm thickness; accepted is dx <= {THICKNESS / 3:.4g} m")

    @property
    def duration(self):
        return self.p["strain_end"] * HEIGHT / self.p["speed"] + 0.5 * self.p["ramp_time"]

    @property
    def frame_interval(self):
        return self.duration / 10.0

    def build(self, device):
        dx = self.p["dx"]
        builder = ModelBuilder(Material(), dx)
        positions = cuboid((WIDTH, HEIGHT, THICKNESS), dx)
        builder.add_particles(positions)
        _, top = add_platens(builder, (0, 0, 0), (WIDTH, HEIGHT, THICKNESS), AXIS, self.p["speed"], self.p["ramp_time"])
        self.probe = UniaxialProbe(positions, AXIS, dx, top, WIDTH * THICKNESS, HEIGHT)
        return builder.finalize(device), {"damage": False}

    def measure(self, model, host, time):
        return self.probe.measure(model, host, time)

    def summarize(self, history, model):
        fit = fit_elastic_constants(history, AXIS)
        mat = model.material
        return {
            "youngs_modulus_measured": fit["youngs_modulus"],
            "youngs_modulus_input": mat.youngs_modulus,
            "youngs_modulus_error": fit["youngs_modulus"] / mat.youngs_modulus - 1.0,
            "youngs_modulus_nominal": fit["youngs_modulus_nominal"],
            "poisson_ratio_measured": fit["poisson_ratio"],
            "poisson_ratio_input": mat.poisson_ratio,
            "poisson_ratio_error": fit["poisson_ratio"] / mat.poisson_ratio - 1.0,
        }
