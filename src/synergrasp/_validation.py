"""Small input-validation helpers with one message form: name the parameter, what was expected, what was given.

They raise :class:`~synergrasp.errors.InvalidParameterError`, never use ``assert``.
"""

from __future__ import annotations

import os

from collections.abc import Sequence

import numpy as np

from synergrasp.errors import InvalidParameterError


def _fail(name: str, expected: str, got: object) -> InvalidParameterError:
    return InvalidParameterError(f"The {name!r} parameter must be {expected}. Got {got} instead.")


def as_batch(name: str, value: object, trailing: Sequence[int]) -> tuple[np.ndarray, bool]:
    """Return ``value`` as a float64 array of shape ``(batch, *trailing)`` and whether it was a single item.

    A single item of shape ``trailing`` becomes a batch of one. Non-finite values are rejected.
    """
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise _fail(name, f"an array of shape (batch, {', '.join(map(str, trailing))})", type(value).__name__)
    trailing = tuple(trailing)
    single = array.shape == trailing
    if single:
        array = array[None]
    if array.ndim != len(trailing) + 1 or array.shape[1:] != trailing:
        shape_text = ", ".join(map(str, ("batch", *trailing)))
        raise _fail(name, f"an array of shape ({shape_text})", f"shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise _fail(name, "finite (no NaN or infinity)", "non-finite values")
    return array, single


def check_positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a float after checking that it is positive (or non-negative)."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise _fail(name, "a number", repr(value))
    if not np.isfinite(number) or number < 0 or (number == 0 and not allow_zero):
        raise _fail(name, "a non-negative number" if allow_zero else "a positive number", repr(value))
    return number


def check_int(name: str, value: object, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """Return ``value`` as an int within ``[minimum, maximum]``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise _fail(name, "an integer", repr(value))
    number = int(value)
    if (minimum is not None and number < minimum) or (maximum is not None and number > maximum):
        low = "-inf" if minimum is None else minimum
        high = "inf" if maximum is None else maximum
        raise _fail(name, f"an integer in [{low}, {high}]", number)
    return number


def machine_memory() -> int:
    """[bytes] this machine's physical memory."""
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def check_fits_in_memory(name: str, count: int, bytes_each: int) -> int:
    """Return ``count`` if ``count`` items of about ``bytes_each`` bytes fit in this machine's memory, else raise
    InvalidParameterError before anything is allocated."""
    needed, available = count * bytes_each, machine_memory()
    if needed > available:
        raise InvalidParameterError(f"The {name!r} parameter asks for {count} items, about {needed / 2**30:.3g} GiB; "
                                    f"this machine has {available / 2**30:.3g} GiB. Ask for fewer.")
    return count


def attribute_numbers(name: str, value: object, kind: type = float) -> np.ndarray:
    """A file attribute that must hold finite numbers, as an array of ``kind`` (float or int); InvalidParameterError
    naming the attribute otherwise (an attribute another program wrote, or a damaged file)."""
    expected = "integers" if kind is int else "numbers"
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        array = np.array(np.nan)
    if isinstance(value, (str, bytes)) or not np.all(np.isfinite(array)) or (
            kind is int and not np.all(array == np.round(array))):
        raise InvalidParameterError(f"The {name!r} attribute must hold finite {expected}. Got {value!r:.80} "
                                    "instead.")
    return array.astype(kind)


def check_workers(workers: int | None) -> int:
    """The number of worker processes ``workers`` asks for: None is every core of this machine, else an int >= 1."""
    return (os.cpu_count() or 1) if workers is None else check_int("workers", workers, minimum=1)


def check_choice(name: str, value: object, choices: Sequence[object]) -> object:
    """Return ``value`` after checking it is one of ``choices``."""
    if value not in choices:
        raise _fail(name, f"one of {', '.join(map(repr, choices))}", repr(value))
    return value


def as_grasp_batch(position: object, rotation: object, joints: object, n_joints: int
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grasp poses and postures as batches of one length: position (N, 3) [m], rotation (N, 3, 3), joints (N, nj)."""
    position, _ = as_batch("position", position, (3,))
    rotation, _ = as_batch("rotation", rotation, (3, 3))
    joints, _ = as_batch("joints", joints, (n_joints,))
    if not len(position) == len(rotation) == len(joints):
        raise InvalidParameterError(
            "The 'position', 'rotation' and 'joints' parameters must have the same number of rows. "
            f"Got {len(position)}, {len(rotation)} and {len(joints)} instead."
        )
    return position, rotation, joints
