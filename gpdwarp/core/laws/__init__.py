"""The damage laws: one module each, registered by name (gpdwarp/core/laws/base.py has the interface).

Importing this package registers the shipped laws, in the order `gpdwarp list` shows them.
"""

from gpdwarp.core.laws.base import (
    CRACK_DAMAGE,
    DAMAGE_LAWS,
    DEFAULT_DAMAGE_LAW,
    LAWS,
    DamageLaw,
    law_class,
    pair_ends,
    register_law,
)
from gpdwarp.core.laws import particle, phasefield, fault, none  # noqa: F401  (registers them)

__all__ = ["CRACK_DAMAGE", "DAMAGE_LAWS", "DEFAULT_DAMAGE_LAW", "LAWS", "DamageLaw", "law_class", "pair_ends",
           "register_law"]
