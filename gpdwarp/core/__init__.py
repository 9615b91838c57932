"""What a step needs: material laws, geometry and placement, heterogeneity, the Model, State and
GPDSolver, typed parameters, and the energy bookkeeping of a State. Imports only gpdwarp.kernels."""
