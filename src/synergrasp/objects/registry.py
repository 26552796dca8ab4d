"""Built-in objects by name, and :func:`get_object`, which also accepts parametric specs and mesh paths."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from synergrasp.errors import InvalidParameterError, NotFoundError
from synergrasp.objects.base import GraspObject
from synergrasp.objects.flask import spray_flask
from synergrasp.objects.description import DESCRIPTION_FORMATS, described_object
from synergrasp.objects.folder import SCALE_SUFFIX, object_folder
from synergrasp.objects.mesh import MESH_FORMATS, Mesh
from synergrasp.objects.spec import FAMILIES, MAX_SIZE, MIN_SIZE, parse_spec


@dataclass(frozen=True)
class ObjectInfo:
    """A built-in object's ``name`` and one-line ``description``."""

    name: str
    description: str


_NAMED: dict[str, tuple[str, Callable[[], GraspObject]]] = {
    "spray_flask": (
        "trigger spray bottle of paper 2 (union of 6 primitives, 9.7 x 7 x 25 cm, origin at its bounding-box centre)",
        spray_flask,
    ),
}
for _family in FAMILIES.values():
    _NAMED[_family.name] = (
        f"{_family.description}; default {_family.spec()}",
        lambda family=_family: family.build(**family.defaults),
    )


def _scaled(text: str) -> tuple[str, float]:
    """``PATH?scale=S`` -> (PATH, S); any other text -> (text, 1)."""
    if SCALE_SUFFIX not in text:
        return text, 1.0
    path, _, value = text.rpartition(SCALE_SUFFIX)
    try:
        scale = float(value)
    except ValueError:
        raise InvalidParameterError(f"The object scale must be a number. Got {value!r} in {text!r} instead.") from None
    if not np.isfinite(scale) or scale <= 0:
        raise InvalidParameterError(f"The object scale must be positive and finite. Got {value!r} instead.")
    return path, scale


def list_objects() -> tuple[ObjectInfo, ...]:
    """The built-in objects (their names are valid for :func:`get_object`), sorted by name."""
    return tuple(ObjectInfo(name, description) for name, (description, _) in sorted(_NAMED.items()))




def _graspable_size(obj: GraspObject, text: str) -> GraspObject:
    """``obj`` if its largest extent is in [MIN_SIZE, MAX_SIZE], else InvalidParameterError (a scan in
    millimetres read as metres, a wrong ``?scale=``) before anything is sized by it."""
    size = float(np.max(obj.aabb.extents))
    if not MIN_SIZE <= size <= MAX_SIZE:
        raise InvalidParameterError(f"The object {text!r} is {size:.3g} m across; an object a hand grasps is "
                                    f"{MIN_SIZE:g} to {MAX_SIZE:g} m (a file in millimetres needs ?scale=0.001)")
    return obj


def get_object(name_or_spec: str | os.PathLike | GraspObject) -> GraspObject:
    """The object for a built-in name (:func:`list_objects`), a parametric spec (``sphere:diameter=0.06``,
    ``cylinder:diameter=0.05,height=0.2``, ``box:length=0.1,width=0.05,height=0.15``), a path to an OBJ, STL or
    PLY mesh file (loaded in its own frame, repaired if it is not watertight), the MJCF or URDF file an object ships
    with (:func:`~synergrasp.objects.description.described_object`), or a DexGraspBench / DexGraspNet object folder
    (:func:`object_folder`); a path may end in ``?scale=S`` (``scale`` multiplies its coordinates). A GraspObject is
    returned as is.

    Raises NotFoundError (listing the names) for an unknown name, MeshError for a bad mesh file or folder,
    InvalidParameterError for a malformed spec.
    """
    if isinstance(name_or_spec, GraspObject):
        return name_or_spec
    if isinstance(name_or_spec, os.PathLike):
        return Mesh.from_file(name_or_spec)
    text = str(name_or_spec).strip()
    if text in _NAMED:
        return _NAMED[text][1]()
    path_text, scale = _scaled(text)
    suffix = Path(path_text).suffix.lower().lstrip(".")
    if suffix in MESH_FORMATS:
        return _graspable_size(Mesh.from_file(path_text, scale=scale), text)
    if suffix in DESCRIPTION_FORMATS:
        return _graspable_size(described_object(path_text, scale=scale, source=text), text)
    if Path(path_text).is_dir():
        return _graspable_size(object_folder(path_text, scale=scale), text)
    if ":" in text:
        return parse_spec(text)  # NotFoundError names the families for an unknown one
    raise NotFoundError("object", text, [*_NAMED, *(f"{name}:..." for name in FAMILIES), "<mesh path .obj/.stl/.ply>",
                                         "<object MJCF .xml or URDF>", "<object folder>"])
