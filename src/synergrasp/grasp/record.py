"""The grasp record: a set of grasps (hand root pose in the object frame + joints) with their quality columns.

A :class:`GraspSet` holds N grasps, one per row, with the columns of the grasp file (``/work/shared/DESIGN.md``,
"Grasp file"). It is validated when built: shapes agree on N, rotations are proper, required float columns are finite.
:mod:`synergrasp.io.grasps` reads and writes it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from synergrasp.errors import InvalidParameterError

ROTATION_TOLERANCE = 1e-6
"""Largest accepted deviation of a stored rotation from orthonormality (max |R^T R - I|) and from det = +1."""

REQUIRED_COLUMNS = ("position", "rotation", "joints", "feasible", "epsilon", "volume", "penetration", "contacts")
POSTURE_COLUMNS = ("pregrasp_position", "pregrasp_rotation", "pregrasp_joints", "squeeze_position",
                   "squeeze_rotation", "squeeze_joints")
"""The optional pregrasp and squeeze postures (root pose and joints each), all present or none."""
OPTIONAL_COLUMNS = ("synergies", "init_position", "init_rotation", "iterations", "log_likelihood", "reached",
                    "success", *POSTURE_COLUMNS)
RESERVED_NAMES = frozenset((*REQUIRED_COLUMNS, *OPTIONAL_COLUMNS, "joint_names"))

# column -> (kind, trailing shape); kind "float" | "bool" | "int"; "nj" is the number of joints, None any size
_COLUMN_SPECS: dict[str, tuple[str, tuple[object, ...]]] = {
    "position": ("float", (3,)),
    "rotation": ("float", (3, 3)),
    "joints": ("float", ("nj",)),
    "feasible": ("bool", ()),
    "epsilon": ("float", ()),
    "volume": ("float", ()),
    "penetration": ("float", ()),
    "contacts": ("int", ()),
    "synergies": ("float", (None,)),
    "init_position": ("float", (3,)),
    "init_rotation": ("float", (3, 3)),
    "iterations": ("int", ()),
    "log_likelihood": ("float", ()),
    "reached": ("bool", ()),
    "success": ("bool", ()),
    "pregrasp_position": ("float", (3,)),
    "pregrasp_rotation": ("float", (3, 3)),
    "pregrasp_joints": ("float", ("nj",)),
    "squeeze_position": ("float", (3,)),
    "squeeze_rotation": ("float", (3, 3)),
    "squeeze_joints": ("float", ("nj",)),
}
PHYSICS_PREFIX = "sim_"
"""Prefix of the file attributes and extra columns a physics test writes (replaced by the next test's); an
infinity in such a column is a measure that does not apply (a grasp the test did not run)."""
TESTED_COLUMN = PHYSICS_PREFIX + "tested"
"""The extra column of an interrupted validation's grasp set: which rows it tested (the others' ``success`` is
False without a test); a validation run again on the set tests only the others
(:func:`synergrasp.sim.validate.resumable_rows`)."""
INTERRUPTED_ATTR = PHYSICS_PREFIX + "interrupted"
"""The attribute that says a grasp set's physics verdicts are those of an interrupted validation."""
_FINITE_COLUMNS = ("position", "rotation", "joints", "epsilon", "volume", "penetration", "synergies", "init_position",
                   "init_rotation", "log_likelihood", *POSTURE_COLUMNS)
_ROTATION_COLUMNS = ("rotation", "init_rotation", "pregrasp_rotation", "squeeze_rotation")


def _problem(name: str, expected: str, got: object) -> InvalidParameterError:
    return InvalidParameterError(f"The {name!r} column must be {expected}. Got {got} instead.")


def _as_kind(name: str, value: object, kind: str) -> np.ndarray:
    array = np.asarray(value)
    if kind == "float":
        if not (np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)):
            raise _problem(name, "numeric", f"dtype {array.dtype}")
        return array.astype(np.float64, copy=False)
    if kind == "int":
        if array.dtype == bool or not np.issubdtype(array.dtype, np.integer):
            raise _problem(name, "integer", f"dtype {array.dtype}")
        return array.astype(np.int64, copy=False)
    if array.dtype != bool:
        if not np.issubdtype(array.dtype, np.integer) or np.any((array != 0) & (array != 1)):
            raise _problem(name, "boolean", f"dtype {array.dtype}")
        array = array.astype(bool)
    return array


def rotation_errors(rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Deviation of each matrix from a proper rotation.

    Args:
        rotations: (N, 3, 3) matrices.

    Returns:
        orthonormality: (N,) max |R^T R - I|; determinant: (N,) |det R - 1|.
    """
    gram = np.einsum("nji,njk->nik", rotations, rotations) - np.eye(3)
    orthonormality = np.abs(gram).max(axis=(1, 2), initial=0.0)
    return orthonormality, np.abs(np.linalg.det(rotations) - 1.0)


@dataclass(frozen=True, eq=False)
class GraspSet:
    """N grasps of one hand on one object, one per row.

    Attributes:
        hand: built-in hand name or MJCF path, as given on the command line.
        object: built-in object name, mesh path or object spec, as given on the command line.
        joint_names: (nj,) names of the hand's hinge/slide joints, in the MJCF's joint order.
        position: (N, 3) origin of the hand's MJCF root body in the object frame, ``p_object_root`` [m].
        rotation: (N, 3, 3) orientation of that body in the object frame, ``R_object_root`` (columns = body axes).
        joints: (N, nj) joint values [rad] (slide joints [m]).
        feasible: (N,) bool, passed the exact checks (penetration, contacts, epsilon).
        epsilon: (N,) Ferrari-Canny Q1 [-].
        volume: (N,) Ferrari-Canny Q2 [-].
        penetration: (N,) deepest penetration of hand geometry into the object (>= 0) [m].
        contacts: (N,) int, hand contact sites within the contact tolerance of the surface.
        synergies: optional (N, ns) synergy coefficients.
        init_position: optional (N, 3) initial ``p_object_root`` of the optimization or synthesis [m].
        init_rotation: optional (N, 3, 3) initial ``R_object_root``.
        iterations: optional (N,) int, optimizer or synthesis iterations.
        log_likelihood: optional (N,) natural-log likelihood under a graspable-space model.
        reached: optional (N,) bool, synthesis reached the likelihood threshold.
        success: optional (N,) bool, physics validation (lift and shake) succeeded.
        pregrasp_position, pregrasp_rotation, pregrasp_joints, squeeze_position, squeeze_rotation, squeeze_joints:
            optional postures before and beyond the grasp (root pose in the object frame [m], joints [rad]), as
            DexGraspBench's records carry them (its ``pregrasp_qpos`` and ``squeeze_qpos``); all six or none.
        extra: other optional columns by name, each an (N, ...) numeric or bool array.
        attrs: file attributes other than format, version, hand and object: tolerances (``friction``,
            ``cone_edges``, ``contact_tolerance``, ``penetration_tolerance``, ...), provenance. Values are str,
            bool, int, float or 1-D arrays.
    """

    hand: str
    object: str
    joint_names: tuple[str, ...]
    position: np.ndarray
    rotation: np.ndarray
    joints: np.ndarray
    feasible: np.ndarray
    epsilon: np.ndarray
    volume: np.ndarray
    penetration: np.ndarray
    contacts: np.ndarray
    synergies: np.ndarray | None = None
    init_position: np.ndarray | None = None
    init_rotation: np.ndarray | None = None
    iterations: np.ndarray | None = None
    log_likelihood: np.ndarray | None = None
    reached: np.ndarray | None = None
    success: np.ndarray | None = None
    pregrasp_position: np.ndarray | None = None
    pregrasp_rotation: np.ndarray | None = None
    pregrasp_joints: np.ndarray | None = None
    squeeze_position: np.ndarray | None = None
    squeeze_rotation: np.ndarray | None = None
    squeeze_joints: np.ndarray | None = None
    extra: Mapping[str, np.ndarray] = field(default_factory=dict)
    attrs: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.hand, str) or not isinstance(self.object, str):
            raise InvalidParameterError(
                f"The 'hand' and 'object' fields must be strings. Got {self.hand!r} and {self.object!r} instead."
            )
        names = tuple(self.joint_names)
        if not all(isinstance(name, str) for name in names) or len(set(names)) != len(names):
            raise _problem("joint_names", "distinct strings", repr(names))
        set_(self, "joint_names", names)
        for name in (*REQUIRED_COLUMNS, *OPTIONAL_COLUMNS):
            value = getattr(self, name)
            if value is not None:
                set_(self, name, _as_kind(name, value, _COLUMN_SPECS[name][0]))
        extra = {}
        for name, value in dict(self.extra).items():
            if not isinstance(name, str) or not name or "/" in name or name in RESERVED_NAMES:
                raise _problem("extra", "named by strings other than the standard columns", repr(name))
            array = np.asarray(value)
            if array.dtype.kind not in "biuf":
                raise _problem(name, "numeric or boolean", f"dtype {array.dtype}")
            extra[name] = array
        set_(self, "extra", extra)
        set_(self, "attrs", dict(self.attrs))
        self.validate()

    def validate(self) -> None:
        """Check shapes, finiteness and rotations; raise :class:`InvalidParameterError` naming the first problem.

        Called on construction; call it again after modifying arrays in place.
        """
        count = len(self.position) if np.ndim(self.position) else 0
        for name, array in self.columns().items():
            trailing = _COLUMN_SPECS[name][1] if name in _COLUMN_SPECS else None
            if trailing is None:  # an extra column: only its row count is fixed
                if array.ndim == 0 or len(array) != count:
                    raise _problem(name, f"an array of {count} rows", f"shape {array.shape}")
                continue
            expected = (count, *(len(self.joint_names) if dim == "nj" else dim for dim in trailing))
            if array.ndim != len(expected) or any(e is not None and e != a for e, a in zip(expected, array.shape)):
                text = ", ".join("N" if i == 0 else "ns" if e is None else str(e) for i, e in enumerate(expected))
                raise _problem(name, f"of shape ({text}) with N = {count}", f"shape {array.shape}")
        for name in _FINITE_COLUMNS:
            array = getattr(self, name)
            if array is not None and not np.all(np.isfinite(array)):
                row = int(np.argwhere(~np.isfinite(array.reshape(len(array), -1)))[0, 0])
                raise _problem(name, "finite (no NaN or infinity)", f"a non-finite value in row {row}")
        for name in _ROTATION_COLUMNS:
            array = getattr(self, name)
            if array is None:
                continue
            orthonormality, determinant = rotation_errors(array)
            bad = np.flatnonzero((orthonormality > ROTATION_TOLERANCE) | (determinant > ROTATION_TOLERANCE))
            if len(bad):
                row = int(bad[0])
                raise _problem(
                    name,
                    f"proper rotations (orthonormal, det +1, within {ROTATION_TOLERANCE:g})",
                    f"row {row} with max |R^T R - I| = {orthonormality[row]:.3g}, "
                    f"det = {np.linalg.det(array[row]):.6g}",
                )
        present = [name for name in POSTURE_COLUMNS if getattr(self, name) is not None]
        if present and len(present) != len(POSTURE_COLUMNS):
            raise _problem("pregrasp_* and squeeze_*", f"all of {', '.join(POSTURE_COLUMNS)} or none",
                           f"only {', '.join(present)}")
        for name in ("penetration", "contacts"):
            negative = np.flatnonzero(getattr(self, name) < 0)
            if len(negative):
                raise _problem(name, ">= 0", f"{getattr(self, name)[negative[0]]} in row {int(negative[0])}")

    def __len__(self) -> int:
        return len(self.position)

    @property
    def n_joints(self) -> int:
        """Number of joints nj."""
        return len(self.joint_names)

    def columns(self) -> dict[str, np.ndarray]:
        """Every present column by name: required, optional, then extra ones."""
        present = {name: getattr(self, name) for name in (*REQUIRED_COLUMNS, *OPTIONAL_COLUMNS)}
        return {name: value for name, value in present.items() if value is not None} | dict(self.extra)

    def select(self, index: slice | Sequence[int] | np.ndarray) -> GraspSet:
        """The rows ``index`` (a slice, integer indices or an (N,) bool mask), with the same names and attrs."""
        if isinstance(index, slice):
            rows: slice | np.ndarray = index
        else:
            rows = np.asarray(index)
            if rows.dtype == bool and rows.shape != (len(self),):
                raise InvalidParameterError(
                    f"The 'index' parameter must be a bool mask of shape ({len(self)},). "
                    f"Got shape {rows.shape} instead."
                )
        standard = {name: getattr(self, name)[rows] for name in (*REQUIRED_COLUMNS, *OPTIONAL_COLUMNS)
                    if getattr(self, name) is not None}
        return replace(self, **standard, extra={name: value[rows] for name, value in self.extra.items()})


def differing_attrs(grasps: GraspSet, attrs: Mapping[str, object]) -> list[str]:
    """The names of ``attrs`` whose values the attributes of ``grasps`` do not share (missing or unequal): where a
    run resumed from ``grasps`` would differ from the run that made them."""
    return [name for name, value in attrs.items()
            if name not in grasps.attrs or not np.array_equal(np.asarray(grasps.attrs[name]), np.asarray(value))]


def empty_grasp_set(hand: str, object: str, joint_names: Iterable[str], attrs: Mapping[str, Any] | None = None
                    ) -> GraspSet:
    """A :class:`GraspSet` with zero rows and only the required columns."""
    joint_names = tuple(joint_names)
    return GraspSet(
        hand=hand, object=object, joint_names=joint_names, position=np.zeros((0, 3)), rotation=np.zeros((0, 3, 3)),
        joints=np.zeros((0, len(joint_names))), feasible=np.zeros(0, bool), epsilon=np.zeros(0), volume=np.zeros(0),
        penetration=np.zeros(0), contacts=np.zeros(0, np.int64), attrs=dict(attrs or {}),
    )


def check_same_layout(reference: GraspSet, other: GraspSet) -> None:
    """Check that ``other`` can follow ``reference``: same hand, object, joint names and columns.

    A set with zero rows and only the required columns fits any layout.

    Raises:
        InvalidParameterError: naming the first difference.
    """
    if (other.hand, other.object, other.joint_names) != (reference.hand, reference.object, reference.joint_names):
        raise InvalidParameterError(
            "The grasp sets must share hand, object and joint names. Got "
            f"{other.hand!r}/{other.object!r} with joints {other.joint_names} and "
            f"{reference.hand!r}/{reference.object!r} with joints {reference.joint_names} instead."
        )
    bare = {name: len(item) == 0 and item.columns().keys() == set(REQUIRED_COLUMNS) for name, item in
            (("reference", reference), ("other", other))}
    if not any(bare.values()) and other.columns().keys() != reference.columns().keys():
        raise InvalidParameterError(
            "The grasp sets must have the same columns. Got "
            f"{sorted(other.columns())} and {sorted(reference.columns())} instead."
        )


def concatenate_grasps(sets: Sequence[GraspSet]) -> GraspSet:
    """Rows of several grasp sets one after another.

    All sets must share hand, object, joint names and the same columns (standard and extra); a set with zero rows
    and only the required columns may be mixed with any other. The attrs are the first set's.
    """
    if not sets:
        raise InvalidParameterError("The 'sets' parameter must hold at least one GraspSet. Got none instead.")
    nonempty = [item for item in sets if len(item)] or [sets[0]]
    first = nonempty[0]
    for item in sets:
        check_same_layout(first, item)
    standard = {f.name: np.concatenate([getattr(item, f.name) for item in nonempty])
                for f in fields(GraspSet) if f.name in _COLUMN_SPECS and getattr(first, f.name) is not None}
    extra = {name: np.concatenate([item.extra[name] for item in nonempty]) for name in first.extra}
    return replace(first, **standard, extra=extra, attrs=dict(sets[0].attrs))
