"""Old module paths kept for one release: each shim fills its namespace from the new module.

A shim at an old path (``handyman/recognizer.py``) is two lines: it calls :func:`moved`
with its globals and the new module(s). Importing it warns once with a
:class:`DeprecationWarning` naming the new path; its names are the new module's objects
(the same functions and classes, not copies).
"""

from __future__ import annotations

import importlib
import warnings
from typing import Any

__all__ = ["moved"]


def moved(namespace: dict[str, Any], *new: str) -> None:
    """Fill the shim ``namespace`` with the names of the modules ``new`` (first is the
    module the old path moved to) and warn that the old path goes in the next release."""
    spec = namespace.get("__spec__")
    old = spec.name if spec is not None else namespace["__name__"]  # the path under ``-m``
    warnings.warn(
        f"{old} moved to {new[0]}; the old path goes in the next release",
        DeprecationWarning,
        stacklevel=3,
    )
    exported: list[str] = []
    for name in new:
        module = importlib.import_module(name)
        namespace.update({k: v for k, v in vars(module).items() if not k.startswith("__")})
        exported += [n for n in getattr(module, "__all__", ()) if n not in exported]
    namespace["__all__"] = exported
