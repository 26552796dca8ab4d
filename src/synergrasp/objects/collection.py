"""The objects of a dataset, as a user lists them: paths, globs, folders of meshes and manifests.

:func:`collect_objects` turns command-line arguments into :class:`ObjectEntry` values, in the order given (a glob's
and a folder's matches sorted by name):

- a built-in name, a parametric spec (``sphere:diameter=0.06``) or a path to an object file (OBJ, STL, PLY, an
  object's MJCF or URDF, with ``?scale=S`` if it is to be scaled): one object;
- a glob (``meshes/*.obj``): every object file or object folder it matches;
- a folder: one object if it is an object folder (the DexGraspBench / DexGraspNet layout, ``mesh/simplified.obj``),
  else every object file and object folder directly in it;
- a manifest, ``.toml`` (``[[object]]`` tables) or ``.csv`` (a header row), each row an ``object`` (anything of the
  first kind; a relative path is relative to the manifest), an optional ``scale`` and an optional ``count`` (the
  object's trials, instead of the run's).

What is listed is checked here (a path that does not exist, an empty glob, a bad manifest, an object listed twice);
whether an object loads is the run's business (a broken mesh is recorded against it, the others go on).
"""

from __future__ import annotations

import csv
import glob
import hashlib
import math
import re
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from synergrasp.digest import files_digest
from synergrasp.errors import InvalidParameterError
from synergrasp.objects.description import DESCRIPTION_FORMATS, description_digest
from synergrasp.objects.mesh import MESH_FORMATS

MANIFEST_COLUMNS = ("object", "scale", "count")
_GLOB_CHARACTERS = re.compile(r"[*\[\]]|\?(?!scale=)")


@dataclass(frozen=True)
class ObjectEntry:
    """One object of a dataset.

    Attributes:
        spec: what :func:`synergrasp.objects.get_object` loads (a path with its ``?scale=S``, a name or a spec).
        count: its number of trials, or None for the run's.
    """

    spec: str
    count: int | None = None

    @property
    def key(self) -> str:
        """A name for the object's files: its file or family name and a hash of its spec, safe in any file system
        (``006_mustard_bottle-3fa2c1d0``)."""
        stem = Path(self.spec.split("?")[0]).stem if _is_path_like(self.spec) else self.spec.split(":")[0]
        stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", stem).strip("._") or "object"
        return f"{stem[:48]}-{hashlib.sha256(self.spec.encode()).hexdigest()[:8]}"


def source_digest(spec: str) -> str:
    """The digest of the files an object spec loads (:mod:`synergrasp.digest`): a mesh file's bytes, an MJCF's or
    URDF's (:func:`~synergrasp.objects.description.description_digest`), every file of an object folder; "" for a
    spec that names no file (a family spec, a built-in name: the code's version covers those)."""
    path = Path(spec.split("?")[0])
    if not _is_path_like(spec) or not path.exists():
        return ""
    if path.is_dir():
        return files_digest(sorted(p for p in path.rglob("*") if p.is_file()), root=path)
    if path.suffix.lower().lstrip(".") in DESCRIPTION_FORMATS:
        return description_digest(path)
    return files_digest([path])


def _is_path_like(text: str) -> bool:
    suffix = Path(text.split("?")[0]).suffix.lower().lstrip(".")
    return suffix in MESH_FORMATS or suffix in DESCRIPTION_FORMATS or "/" in text or Path(text).exists()


def _is_object_file(path: Path) -> bool:
    suffix = path.suffix.lower().lstrip(".")
    return path.is_file() and (suffix in MESH_FORMATS or suffix in DESCRIPTION_FORMATS)


def _is_object_folder(path: Path) -> bool:
    return (path / "mesh" / "simplified.obj").is_file()


def _objects_in(paths: Sequence[Path]) -> list[str]:
    return [str(p) for p in sorted(paths) if _is_object_file(p) or (p.is_dir() and _is_object_folder(p))]


def _count(value: object, where: str) -> int | None:
    if value is None or value == "":
        return None
    try:
        count = int(str(value))
    except ValueError:
        raise InvalidParameterError(f"{where}: count must be a whole number of trials. Got {value!r}.") from None
    if count < 1:
        raise InvalidParameterError(f"{where}: count must be at least 1. Got {count}.")
    return count


def _scaled(spec: str, value: object, where: str) -> str:
    if value is None or value == "":
        return spec
    try:
        scale = float(str(value))
    except ValueError:
        raise InvalidParameterError(f"{where}: scale must be a number. Got {value!r}.") from None
    if not (math.isfinite(scale) and scale > 0):
        raise InvalidParameterError(f"{where}: scale must be a positive finite number. Got {value!r}.")
    if not _is_path_like(spec):
        raise InvalidParameterError(f"{where}: scale applies to an object file or folder, not to {spec!r}.")
    if "?scale=" in spec:
        raise InvalidParameterError(f"{where}: {spec!r} has a scale already.")
    return f"{spec}?scale={scale:g}"


def _manifest_rows(path: Path) -> list[dict[str, object]]:
    try:
        if path.suffix.lower() == ".toml":
            data = tomllib.loads(path.read_text())
            rows = data.get("object")
            if not isinstance(rows, list) or not all(isinstance(row, dict) for row in rows):
                raise InvalidParameterError(f"manifest {path}: needs [[object]] tables (object = ..., scale, count)")
        else:
            with path.open(newline="") as handle:
                reader = csv.DictReader(handle)
                if reader.fieldnames is None or "object" not in [name.strip() for name in reader.fieldnames]:
                    raise InvalidParameterError(f"manifest {path}: needs a header row with an 'object' column")
                rows = [{key.strip(): (value or "").strip() for key, value in row.items() if key is not None}
                        for row in reader]
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, csv.Error) as error:
        raise InvalidParameterError(f"manifest {path}: {' '.join(str(error).split())}") from None
    for number, row in enumerate(rows, start=1):
        unknown = sorted(set(row) - set(MANIFEST_COLUMNS))
        if unknown:
            raise InvalidParameterError(f"manifest {path}, object {number}: unknown field {unknown[0]!r} "
                                        f"(known: {', '.join(MANIFEST_COLUMNS)})")
        if not isinstance(row.get("object"), str) or not row["object"].strip():
            raise InvalidParameterError(f"manifest {path}, object {number}: 'object' is missing")
    return rows


def _from_manifest(path: Path) -> list[ObjectEntry]:
    entries = []
    for number, row in enumerate(_manifest_rows(path), start=1):
        where = f"manifest {path}, object {number}"
        spec = str(row["object"]).strip()
        base, mark, query = spec.partition("?")
        if _is_path_like(spec) and not Path(base).is_absolute():
            spec = f"{path.parent / base}{mark}{query}"
        _check_exists(spec, where)
        entries.append(ObjectEntry(_scaled(spec, row.get("scale"), where), _count(row.get("count"), where)))
    return entries


def _check_exists(spec: str, where: str) -> None:
    base = spec.split("?")[0]
    if _is_path_like(spec) and not Path(base).exists():
        raise InvalidParameterError(f"{where}: {base} does not exist")


def collect_objects(arguments: Sequence[str]) -> list[ObjectEntry]:
    """The objects ``arguments`` list (module docstring), in order.

    Raises:
        InvalidParameterError: nothing listed, a path that does not exist, a glob or folder with no object in it,
            a bad manifest, or an object listed twice.
    """
    entries: list[ObjectEntry] = []
    for argument in arguments:
        text = str(argument).strip()
        path = Path(text)
        if path.suffix.lower() in (".toml", ".csv") and path.is_file():
            entries += _from_manifest(path)
        elif _GLOB_CHARACTERS.search(text) and not path.exists():
            matches = _objects_in([Path(p) for p in glob.glob(text)])
            if not matches:
                raise InvalidParameterError(f"{text}: no object file or object folder matches")
            entries += [ObjectEntry(m) for m in matches]
        elif path.is_dir() and not _is_object_folder(path):
            matches = _objects_in(list(path.iterdir()))
            if not matches:
                raise InvalidParameterError(f"{text}: no object file (OBJ, STL, PLY, MJCF, URDF) or object folder "
                                            "in this folder")
            entries += [ObjectEntry(m) for m in matches]
        else:
            _check_exists(text, "object")
            entries.append(ObjectEntry(text))
    if not entries:
        raise InvalidParameterError("no objects given")
    seen: set[str] = set()
    for entry in entries:
        if entry.spec in seen:
            raise InvalidParameterError(f"object {entry.spec} is listed twice")
        seen.add(entry.spec)
    return entries
