"""gpdwarp: General Particle Dynamics of dynamic fracture in 3D heterogeneous brittle rock, on NVIDIA Warp.

Data flows one way: scene -> ModelBuilder -> Model (reference configuration) -> State
(per-step arrays) -> GPDSolver.step(state_in, state_out, dt) -> recorders.
"""

from gpdwarp.material import Material
from gpdwarp.model import Model, ModelBuilder, Plane
from gpdwarp.solver import GPDSolver
from gpdwarp.state import State

__version__ = "0.1.0"
__all__ = ["Material", "Model", "ModelBuilder", "Plane", "GPDSolver", "State", "__version__"]
