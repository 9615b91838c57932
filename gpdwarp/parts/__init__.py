"""Pieces scenes are built from and the probes they read: uniaxial platens and gauges, bend pins
and heads, crack tracking, fracture summaries and fragments. Imports gpdwarp.core and gpdwarp.kernels."""
