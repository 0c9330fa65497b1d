"""Lazy package exports (PEP 562): a name is imported from its module on first access.

``import shipid`` then costs next to nothing, and each heavy library (numba, pandas,
scikit-learn, matplotlib) is imported only by the code that uses it.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping, Sequence
from types import ModuleType
from typing import Any


def lazy_exports(
    package: str, exports: Mapping[str, Sequence[str]]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package``: ``exports`` maps a module to the names
    it provides.  A resolved name is cached in the package's namespace; a name that is also a
    submodule of ``package`` (``shipid.simulate``) stays the exported object when that
    submodule is imported."""
    origin = {name: module for module, names in exports.items() for name in names}
    namespace = sys.modules[package]

    def __getattr__(name: str) -> Any:
        if name not in origin:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(origin[name]), name)
        setattr(namespace, name, value)
        return value

    def __dir__() -> list[str]:
        return sorted({*namespace.__dict__, *origin})

    class _Package(ModuleType):
        def __setattr__(self, name: str, value: Any) -> None:
            if (
                name in origin
                and isinstance(value, ModuleType)
                and value.__name__ == f"{package}.{name}"
            ):
                value = getattr(value, name)
            super().__setattr__(name, value)

    namespace.__class__ = _Package
    return __getattr__, __dir__
