"""Scenes of gpdwarp, one short file each; importing this package registers them."""

from gpdwarp.scenarios import ucs, ucs_elastic, nscb  # noqa: F401
