"""HDF5 helpers shared by the file formats: opening with clear errors, strings, attributes, format checks."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from synergrasp.atomic import atomic_path
from synergrasp.errors import FileFormatError, InvalidParameterError

FORMAT_ATTR = "format"
VERSION_ATTR = "version"


def file_error(path: str | os.PathLike[str], problem: str) -> FileFormatError:
    """A one-line :class:`FileFormatError` naming the file and the problem."""
    return FileFormatError(f"{os.fspath(path)}: {' '.join(str(problem).split())}")


@contextlib.contextmanager
def open_for_reading(path: str | os.PathLike[str], file_format: str, version: int) -> Iterator[h5py.File]:
    """Open an HDF5 file of the given format and version for reading.

    Raises:
        FileFormatError: missing file, not HDF5, another format, or a newer or invalid version.
    """
    path = Path(path)
    if not path.is_file():
        raise file_error(path, "no such file")
    if not h5py.is_hdf5(path):
        raise file_error(path, "not an HDF5 file")
    try:
        handle = h5py.File(path, "r")
    except OSError as error:
        raise file_error(path, f"cannot be opened as HDF5 ({error})") from None
    with handle:
        found = read_attr(handle, FORMAT_ATTR)
        if found != file_format:
            what = "has no 'format' attribute" if found is None else f"has format {found!r}"
            raise file_error(path, f"not a {file_format} file ({what})")
        found_version = read_attr(handle, VERSION_ATTR)
        if isinstance(found_version, bool) or not isinstance(found_version, int):
            raise file_error(path, f"attribute 'version' must be an integer, got {found_version!r}")
        if found_version != version:
            raise file_error(path, f"{file_format} version {found_version} is not supported (this synergrasp reads "
                                   f"version {version})")
        yield handle


@contextlib.contextmanager
def open_for_writing(path: str | os.PathLike[str], file_format: str, version: int) -> Iterator[h5py.File]:
    """Create an HDF5 file atomically (see :func:`~synergrasp.atomic.atomic_path`) with its format attributes."""
    with atomic_path(path) as temporary:
        with h5py.File(temporary, "w") as handle:
            handle.attrs[FORMAT_ATTR] = file_format
            handle.attrs[VERSION_ATTR] = version
            yield handle


def _attr_value(value: Any) -> Any:
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "OSU":
            return tuple(item.decode("utf-8") if isinstance(item, bytes) else str(item) for item in value)
        return value
    return value


def read_attr(node: h5py.HLObject, name: str) -> Any:
    """Attribute ``name`` as a Python value (str, bool, int, float, tuple of str, or array), or None if absent."""
    if name not in node.attrs:
        return None
    return _attr_value(node.attrs[name])


def read_attrs(node: h5py.HLObject, skip: Iterable[str] = ()) -> dict[str, Any]:
    """All attributes of ``node`` but ``skip``, as Python values."""
    skipped = set(skip)
    return {name: read_attr(node, name) for name in node.attrs if name not in skipped}


def check_attrs(attrs: Mapping[str, Any], reserved: Iterable[str]) -> dict[str, Any]:
    """Attributes as HDF5-storable values: str, bool, int, float, or 1-D sequences of numbers or strings.

    Raises:
        InvalidParameterError: a reserved or non-string key, or a value of another type.
    """
    reserved = set(reserved)
    stored: dict[str, Any] = {}
    for name, value in attrs.items():
        if not isinstance(name, str) or not name or name in reserved:
            raise InvalidParameterError(
                f"The attribute names must be strings other than {', '.join(sorted(reserved))}. Got {name!r} instead."
            )
        if isinstance(value, (str, bool, int, float, np.bool_, np.integer, np.floating)):
            stored[name] = value
            continue
        array = np.asarray(value) if isinstance(value, (list, tuple, np.ndarray)) else None
        if array is not None and array.ndim == 1 and array.dtype.kind in "biufU":
            stored[name] = (np.array(array.tolist(), dtype=h5py.string_dtype()) if array.dtype.kind == "U"
                            else array)
            continue
        raise InvalidParameterError(
            f"The attribute {name!r} must be a str, bool, int, float or 1-D sequence of them. Got {value!r} instead."
        )
    return stored


def write_attrs(node: h5py.HLObject, attrs: Mapping[str, Any]) -> None:
    """Store already-checked attributes (see :func:`check_attrs`)."""
    for name, value in attrs.items():
        node.attrs[name] = value


def write_strings(group: h5py.Group, name: str, values: Iterable[str]) -> None:
    """Store strings as a 1-D variable-length UTF-8 dataset."""
    group.create_dataset(name, data=np.array(list(values), dtype=h5py.string_dtype()), dtype=h5py.string_dtype())


def read_strings(dataset: h5py.Dataset) -> tuple[str, ...]:
    """A 1-D string dataset as a tuple of str."""
    if dataset.ndim != 1 or dataset.dtype.kind not in "OS":
        raise InvalidParameterError(f"The {dataset.name!r} dataset must hold a 1-D list of strings. "
                                    f"Got dtype {dataset.dtype} of shape {dataset.shape} instead.")
    return tuple(dataset.asstr()[()].tolist()) if len(dataset) else ()


def read_array(dataset: h5py.Dataset) -> np.ndarray:
    """A numeric or boolean dataset as a NumPy array."""
    if dataset.dtype.kind not in "biuf":
        raise InvalidParameterError(f"The {dataset.name!r} dataset must be numeric or boolean. "
                                    f"Got dtype {dataset.dtype} instead.")
    return dataset[()]
