"""HDF5 helpers shared by the file formats: opening with clear errors, strings, attributes, format checks.

A damaged HDF5 file can crash the HDF5 library itself (a segmentation fault while reading a mangled attribute),
which no ``try`` can catch. So every file synergrasp writes starts with a checksum block: HDF5's user block
(:data:`USER_BLOCK` bytes that the library leaves alone) holds :data:`CHECKSUM_MAGIC`, the CRC-32 and the length of
the rest of the file. A reader checks it before HDF5 sees the file. A file whose checksum does not match (damaged,
or edited since, with h5py say) or that has none (another program's, or written before the block existed) is first
read whole by a child process (:func:`_probe_in_child`); only a file that process reads without dying is opened
here. Any error HDF5 raises while a file is read is a one-line :class:`FileFormatError`.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import zlib
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from synergrasp.atomic import atomic_path
from synergrasp.errors import FileFormatError, InvalidParameterError, SynergraspError

FORMAT_ATTR = "format"
VERSION_ATTR = "version"


def file_error(path: str | os.PathLike[str], problem: str) -> FileFormatError:
    """A one-line :class:`FileFormatError` naming the file and the problem."""
    return FileFormatError(f"{os.fspath(path)}: {' '.join(str(problem).split())}")


USER_BLOCK = 512
"""[bytes] the HDF5 user block at the start of every file synergrasp writes: the checksum block."""
CHECKSUM_MAGIC = b"synergrasp-checksum"
"""How the checksum block starts: ``synergrasp-checksum crc32=XXXXXXXX length=N`` and NUL padding."""
PROBE_TIMEOUT = 120.0
"""[s] the longest the child process may take to read an unverified file."""
_PROBE = """import sys, h5py
def visit(name, node):
    dict(node.attrs)
    if isinstance(node, h5py.Dataset):
        node[()]
with h5py.File(sys.argv[1], "r") as handle:
    dict(handle.attrs)
    handle.visititems(visit)
"""
_HDF5_ERRORS = (RuntimeError, KeyError, OSError, ValueError, TypeError, AttributeError, IndexError)
"""What h5py raises on a damaged file (and what our readers then raise on the half-read values)."""


_CRC_CHUNK = 1 << 20
"""[bytes] read at a time while a checksum is computed (a large file is never held whole)."""


def _crc_and_length(stream: Any) -> tuple[int, int]:
    """The CRC-32 and the length of what is left of ``stream``."""
    crc = length = 0
    while chunk := stream.read(_CRC_CHUNK):
        crc, length = zlib.crc32(chunk, crc), length + len(chunk)
    return crc, length


def stamp_checksum(path: str | os.PathLike[str]) -> None:
    """Write the checksum block of the HDF5 file at ``path`` (made with ``userblock_size=USER_BLOCK``)."""
    with open(path, "r+b") as stream:
        stream.seek(USER_BLOCK)
        crc, length = _crc_and_length(stream)
        stream.seek(0)
        stream.write((CHECKSUM_MAGIC + f" crc32={crc:08x} length={length}\n".encode()).ljust(USER_BLOCK, b"\0"))


def _checksum_matches(path: Path) -> bool:
    """True when the file starts with a checksum block that matches the rest of it."""
    with open(path, "rb") as stream:
        block = stream.read(USER_BLOCK)
        if not block.startswith(CHECKSUM_MAGIC):
            return False
        try:
            fields = dict(item.split(b"=", 1) for item in block.rstrip(b"\0").split()[1:])
            expected = int(fields[b"crc32"], 16), int(fields[b"length"])
        except (ValueError, KeyError):
            return False
        return _crc_and_length(stream) == expected


def _probe_in_child(path: Path) -> None:
    """Read every attribute and dataset of ``path`` in a child process; FileFormatError if it dies or fails."""
    try:
        result = subprocess.run([sys.executable, "-c", _PROBE, os.fspath(path)], capture_output=True, text=True,
                                timeout=PROBE_TIMEOUT, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        raise file_error(path, f"damaged: reading it took more than {PROBE_TIMEOUT:g} s") from None
    if result.returncode:
        lines = result.stderr.strip().splitlines()
        why = f"HDF5 cannot read it ({lines[-1]})" if result.returncode > 0 and lines else "it crashes HDF5"
        raise file_error(path, f"damaged: {why}")


@contextlib.contextmanager
def open_for_reading(path: str | os.PathLike[str], file_format: str, version: int) -> Iterator[h5py.File]:
    """Open an HDF5 file of the given format and version for reading (its checksum checked: module docstring).

    Raises:
        FileFormatError: missing file, not HDF5, damaged, another format, or a newer or invalid version; any error
            HDF5 raises while the file is read in the ``with`` block.
    """
    path = Path(path)
    if not path.is_file():
        raise file_error(path, "no such file")
    if not h5py.is_hdf5(path):
        raise file_error(path, "not an HDF5 file")
    if not _checksum_matches(path):
        _probe_in_child(path)
    try:
        handle = h5py.File(path, "r")
    except OSError as error:
        raise file_error(path, f"cannot be opened as HDF5 ({error})") from None
    with handle:
        try:
            found = read_attr(handle, FORMAT_ATTR)
            if found != file_format:
                what = "has no 'format' attribute" if found is None else f"has format {found!r}"
                raise file_error(path, f"not a {file_format} file ({what})")
            found_version = read_attr(handle, VERSION_ATTR)
            if isinstance(found_version, bool) or not isinstance(found_version, int):
                raise file_error(path, f"attribute 'version' must be an integer, got {found_version!r}")
            if found_version != version:
                raise file_error(path, f"{file_format} version {found_version} is not supported (this synergrasp "
                                       f"reads version {version})")
            yield handle
        except SynergraspError:
            raise
        except _HDF5_ERRORS as error:
            raise file_error(path, f"damaged or not a valid {file_format} file ({type(error).__name__}: "
                                   f"{error})") from None


@contextlib.contextmanager
def open_for_writing(path: str | os.PathLike[str], file_format: str, version: int) -> Iterator[h5py.File]:
    """Create an HDF5 file atomically (see :func:`~synergrasp.atomic.atomic_path`) with its format attributes and
    its checksum block."""
    with atomic_path(path) as temporary:
        with h5py.File(temporary, "w", userblock_size=USER_BLOCK) as handle:
            handle.attrs[FORMAT_ATTR] = file_format
            handle.attrs[VERSION_ATTR] = version
            yield handle
        stamp_checksum(temporary)


def _text(value: bytes | str) -> str:
    """UTF-8 text (UnicodeError, a ValueError, for bytes that are not UTF-8 or a str h5py decoded with escapes)."""
    text = value.decode("utf-8") if isinstance(value, bytes) else str(value)
    text.encode("utf-8")
    return text


def _attr_value(value: Any) -> Any:
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bytes, str)):
        return _text(value)
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "OSU":
            return tuple(_text(item) for item in value.reshape(-1))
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


def read_array(dataset: h5py.Dataset, *, allow_nan: bool = False, allow_infinite: bool = False) -> np.ndarray:
    """A numeric or boolean dataset as a NumPy array; InvalidParameterError for another dtype, and for a NaN or an
    infinity unless the caller allows them (a value a format defines as "not known" or "no limit")."""
    if dataset.dtype.kind not in "biuf":
        raise InvalidParameterError(f"The {dataset.name!r} dataset must be numeric or boolean. "
                                    f"Got dtype {dataset.dtype} instead.")
    array = dataset[()]
    if array.dtype.kind == "f":
        bad = ~np.isfinite(array) & ~(allow_nan & np.isnan(array)) & ~(allow_infinite & np.isinf(array))
        if bad.any():
            first = tuple(np.argwhere(bad)[0])
            where = f" at row {int(first[0])}" if array.ndim else ""
            value = array[first]
            allowed = " (or infinite)" if allow_infinite else " (or NaN)" if allow_nan else ""
            raise InvalidParameterError(f"The {dataset.name.lstrip('/')!r} dataset must be finite{allowed}. Got "
                                        f"{value}{where} instead.")
    return array
