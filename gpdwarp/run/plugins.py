"""Plug-ins: Python files a user's run imports first, to register damage laws or scenes of their own.

`gpdwarp --plugin my_law.py run ucs --set damage_law=my_law` imports my_law.py (its
`@register_law` classes register themselves, gpdwarp/core/laws/base.py) before the scene's
parameters are checked. A run records the files it loaded in config.json (`plugins`), and
`gpdwarp run --resume` loads them again. A plug-in is code, run as it is: load only your own.
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
from pathlib import Path

from gpdwarp.core.params import ParameterError

# path -> module, in the order loaded
LOADED: dict[str, object] = {}


def load_plugin(path) -> object:
    """Import the Python file `path` once (ParameterError if it is missing or fails to import)."""
    path = Path(path).expanduser().resolve()
    key = str(path)
    if key in LOADED:
        return LOADED[key]
    if not path.is_file() or path.suffix != ".py":
        raise ParameterError(f"--plugin '{path}' is not accepted: a Python file (.py) that exists")
    # a module name of its own per file (Warp names a kernel module after it)
    name = f"gpdwarp_plugin_{path.stem}_{hashlib.sha1(key.encode()).hexdigest()[:8]}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as exc:  # noqa: BLE001 - any error in the user's file is bad input
        del sys.modules[name]
        raise ParameterError(f"--plugin '{path}' failed to import: {type(exc).__name__}: {exc}") from None
    LOADED[key] = module
    return module


def loaded_plugins() -> list[str]:
    """The files loaded so far (config.json's `plugins`)."""
    return list(LOADED)
