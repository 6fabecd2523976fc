"""Slicing strategies behind a registry: a strategy is one function, registered by name.

A strategy takes ``(mesh, params, *, input_info, progress)`` and returns a
:class:`~nuslice.SliceResult`. The paper's method is ``"gauss-fit"``.
"""

from __future__ import annotations

from typing import Callable

from ..slicing.engine import slice_prepared

__all__ = ["register", "get_strategy", "STRATEGIES"]

STRATEGIES: dict[str, Callable] = {}


def register(name: str):
    """Decorator: register a strategy function under ``name``."""

    def deco(fn):
        STRATEGIES[name] = fn
        return fn

    return deco


def get_strategy(name: str) -> Callable:
    """The strategy called ``name``; ``ValueError`` listing the known ones otherwise."""
    if name not in STRATEGIES:
        raise ValueError(f"unknown strategy {name!r}; choose one of {', '.join(sorted(STRATEGIES))}")
    return STRATEGIES[name]


@register("gauss-fit")
def gauss_fit(mesh, params, *, input_info, progress=None):
    """The paper's method: Gauss-map plane fit, translate/rotate into the window."""
    return slice_prepared(mesh, params, input_info=input_info, progress=progress, strategy="gauss-fit")


def _discover() -> None:
    """Import every strategy module of this package, so each registers itself."""
    import importlib
    import pkgutil

    for m in pkgutil.iter_modules(__path__):
        if not m.name.startswith("_"):
            importlib.import_module(f"{__name__}.{m.name}")


_discover()
