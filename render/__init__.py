"""What users look at: off-screen renders of run frames and plots of run histories.

    gpdwarp.render.frames  pyvista renders: per-frame PNGs (front, oblique, mid-plane cut), strip, movie
    gpdwarp.render.plots   matplotlib plots: stress-strain, DIF vs strain rate, fragments, NSCB crack tip
    gpdwarp.render.cli     the `gpdwarp render RUN_DIR` command

Importing this package imports neither pyvista nor matplotlib; the modules do when used.
"""
