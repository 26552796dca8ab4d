"""Parametric object specs: ``family:key=value,...`` (e.g. ``cylinder:diameter=0.05,height=0.2``), and the object
families and size ranges of paper 1 (Learning Grasps in a Synergy-based Framework)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from synergrasp.errors import InvalidParameterError, NotFoundError
from synergrasp.objects.base import GraspObject
from synergrasp.objects.primitives import Box, Cylinder, Sphere


@dataclass(frozen=True)
class ParameterRange:
    """Closed range ``[low, high]`` [m] of one size parameter."""

    low: float
    high: float


@dataclass(frozen=True)
class ObjectFamily:
    """A parametric family: its size ``defaults`` [m] (every key it accepts), a builder, and a description.

    ``paper1_ranges``: the ranges of paper 1's training objects for the parameters the paper gives.
    """

    name: str
    description: str
    defaults: Mapping[str, float]
    build: Callable[..., GraspObject]
    paper1_ranges: Mapping[str, ParameterRange]

    def spec(self, **values: float) -> str:
        """The spec string for this family with ``values`` (missing keys take the defaults)."""
        merged = {**self.defaults, **values}
        return f"{self.name}:" + ",".join(f"{key}={merged[key]:g}" for key in self.defaults)


FAMILIES: dict[str, ObjectFamily] = {
    family.name: family
    for family in (
        ObjectFamily(
            "sphere",
            "a sphere (key: diameter [m])",
            {"diameter": 0.06},
            lambda diameter: Sphere(diameter / 2),
            {"diameter": ParameterRange(0.027, 0.096)},
        ),
        ObjectFamily(
            "cylinder",
            "an upright cylinder, axis z (keys: diameter, height [m])",
            {"diameter": 0.05, "height": 0.2},
            lambda diameter, height: Cylinder(diameter / 2, height),
            {"diameter": ParameterRange(0.012, 0.075), "height": ParameterRange(0.16, 0.25)},
        ),
        ObjectFamily(
            "box",
            "a box, length along x, width along y, height along z (keys: length, width, height [m])",
            {"length": 0.1, "width": 0.05, "height": 0.15},
            lambda length, width, height: Box.from_size((length, width, height)),
            {"length": ParameterRange(0.085, 0.12)},
        ),
    )
}
"""The parametric families, by name. A family's name alone is its default object."""

PAPER1_FAMILIES: dict[str, dict[str, ParameterRange]] = {name: dict(f.paper1_ranges) for name, f in FAMILIES.items()}
"""Paper 1's training objects: 11 spheres of 2.7-9.6 cm diameter, 11 cylinders 16-25 cm tall and 1.2-7.5 cm
across, and boxes 8.5-12 cm long (the paper gives no range for the boxes' other sides)."""


MIN_SIZE = 1e-4
"""[m] the smallest dimension of a parametric object, and the smallest extent of any object (a tenth of a
millimetre)."""
MAX_SIZE = 10.0
"""[m] the largest dimension of a parametric object, and the largest extent of any object: nothing larger is an
object a hand grasps."""


def parse_spec(spec: str) -> GraspObject:
    """The object of a spec ``family`` (the family's default object) or ``family:key=value,key=value`` with every
    key of the family (values in metres). Raises NotFoundError for an unknown family, InvalidParameterError for an
    unknown, repeated or missing key, an empty item, or a value that is not a number in [:data:`MIN_SIZE`,
    :data:`MAX_SIZE`]: a half-written spec is a mistake more often than a wish for the defaults."""
    family_name, colon, body = spec.partition(":")
    family_name = family_name.strip()
    if family_name not in FAMILIES:
        raise NotFoundError("object family", family_name, FAMILIES)
    family = FAMILIES[family_name]
    values: dict[str, float] = {}
    items = [part.strip() for part in body.split(",")] if colon else []
    if not all(items):
        raise InvalidParameterError(f"object spec {spec!r} has an empty item; give every size, as in "
                                    f"{family.spec()!r}, or none ({family_name!r}, the default)")
    for item in items:
        key, equals, text = (piece.strip() for piece in item.partition("="))
        if key not in family.defaults:
            raise InvalidParameterError(
                f"unknown key {key!r} in object spec {spec!r}; {family_name} takes: {', '.join(family.defaults)}"
            )
        if key in values:
            raise InvalidParameterError(f"key {key!r} given twice in object spec {spec!r}")
        try:
            number = float(text) if equals else math.nan
        except ValueError:
            number = math.nan
        if not (math.isfinite(number) and number > 0):
            raise InvalidParameterError(
                f"value of {key!r} in object spec {spec!r} must be a positive number in metres; got {text!r}"
            )
        if not MIN_SIZE <= number <= MAX_SIZE:
            raise InvalidParameterError(f"value of {key!r} in object spec {spec!r} must be in [{MIN_SIZE:g}, "
                                        f"{MAX_SIZE:g}] m (an object a hand grasps); got {text!r}")
        values[key] = number
    missing = [key for key in family.defaults if key not in values]
    if colon and missing:
        raise InvalidParameterError(f"object spec {spec!r} does not give {', '.join(missing)}; give every size, as "
                                    f"in {family.spec(**values)!r}, or none ({family_name!r}, the default)")
    return family.build(**{**family.defaults, **values})
