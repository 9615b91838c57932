"""gpdwarp: General Particle Dynamics of dynamic fracture in 3D heterogeneous brittle rock, on NVIDIA Warp.

Data flows one way: scene -> ModelBuilder -> Model (reference configuration) -> State
(per-step arrays) -> GPDSolver.step(state_in, state_out, dt) -> recorders.

Layers, each importing only those below it (tests/test_layout.py): gpdwarp.kernels, gpdwarp.core
(what a step needs), gpdwarp.parts (what scenes are built from), gpdwarp.run (one run),
gpdwarp.scenarios (the shipped scenes), gpdwarp.studies (many runs), then gpdwarp.cli and this
package facade on top; gpdwarp.render reads run directories and imports only itself.
"""

import gpdwarp.scenarios  # noqa: F401  (registers the shipped scenes for gpdwarp.run.scene.scene_class)
from gpdwarp.core.material import Material
from gpdwarp.core.model import Model, ModelBuilder, Plane
from gpdwarp.core.solver import GPDSolver
from gpdwarp.core.state import State
from gpdwarp.core.version import VERSION as __version__

__all__ = ["Material", "Model", "ModelBuilder", "Plane", "GPDSolver", "State", "__version__"]
