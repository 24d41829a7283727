"""The catalog of built-in shapes: the numerical examples, the benchmark plate and the real parts.

A static table, name -> builder, in the order docs/cli.md lists them:
:func:`get_example` builds one (scaled on request) as an
:class:`~drakegrasp.catalog.example.Example`; :data:`PARTS` holds the real
parts' full specifications (:class:`~drakegrasp.catalog.parts.PartSpec`:
3D build, material, default fingertip). Pure data: no pydrake.
"""

from __future__ import annotations

from typing import Callable

from drakegrasp.catalog import bench_shapes, examples, parts
from drakegrasp.catalog.example import Example
from drakegrasp.catalog.parts import PARTS, PartSpec, get_part
from drakegrasp.errors import UnknownExampleError

__all__ = ["CATALOG", "PARTS", "Example", "PartSpec", "example_names", "get_example", "get_part",
           "is_real_part"]

#: Every built-in shape by name: the numerical examples, plate-holes, bench-1m, then the real parts.
CATALOG: dict[str, Callable[[], Example]] = {
    **examples.BUILDERS,
    "bench-1m": bench_shapes.bench_example,
    **{name: spec.example for name, spec in parts.PARTS.items()},
}


def example_names() -> list[str]:
    """The names of every built-in shape, in catalog order."""
    return list(CATALOG)


def is_real_part(name: str) -> bool:
    """Whether ``name`` is one of the real parts (with a 3D build and a default fingertip)."""
    return name in PARTS


def get_example(name: str, scale: float = 1.0) -> Example:
    """The built-in shape ``name`` as an :class:`Example`, every length multiplied by ``scale``."""
    if name not in CATALOG:
        raise UnknownExampleError(f"unknown example {name!r}; known: {', '.join(CATALOG)}")
    example = CATALOG[name]()
    return example if scale == 1.0 else example.scaled(scale)
