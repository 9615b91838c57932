"""One run: the Scene interface and registry, the loop (Run) with its guards, signals, run
directory, recorders and checkpoints. Imports gpdwarp.parts, gpdwarp.core and gpdwarp.kernels."""
