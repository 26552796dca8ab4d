"""The hand demonstration record: one grasp per row (object, grasp type, fingertips and palm pose, subject).

Frames: every position and orientation is in the *object frame* (the object's own frame, see
:mod:`synergrasp.objects`), except the object pose, which is in the motion-capture *global frame* of the arm
recordings (Xsens MVN: right-handed, z up) and links a row to its MVNX file.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from synergrasp.errors import InvalidParameterError

GRASP_TYPES = ("power", "precision", "lateral")
"""The grasp types of paper 1's taxonomy bit (power / precision for spheres and cylinders, lateral for boxes)."""

FINGERTIP_NAMES = ("thumb", "index", "middle", "ring", "little")
"""Order of the five fingertips in ``fingertips``."""

OBJECT_DIMENSION_NAMES = ("diameter", "height", "length")
"""Paper 1's object inputs: for spheres height = diameter and length = 0; cylinders length = 0; boxes diameter =
the box's width (the side across the grasp), height, length."""


@dataclass(frozen=True)
class HandRecording:
    """Hand demonstrations, N grasps.

    Attributes:
        object_spec: (N,) object spec strings (``sphere:diameter=0.05``; see :func:`synergrasp.objects.parse_spec`).
        object_family: (N,) "sphere" | "cylinder" | "box".
        object_dimensions: (N, 3) [m] diameter, height, length (see OBJECT_DIMENSION_NAMES).
        grasp_type: (N,) one of GRASP_TYPES.
        fingertips: (N, 5, 3) [m] measured fingertip positions (FINGERTIP_NAMES order), object frame.
        palm_position: (N, 3) [m] palm centre, object frame (``p_object_palm``).
        palm_quaternion: (N, 4) palm orientation (w, x, y, z), object frame; palm axes: +x radial (thumb side),
            +y distal (toward the fingers), +z palmar (out of the palm).
        subject: (N,) int subject id.
        hand_length: (N,) [m] the subject's hand length (wrist crease to middle fingertip).
        object_position_global: (N, 3) [m] object origin in the motion-capture global frame.
        object_quaternion_global: (N, 4) object orientation in the global frame.
        arm_recording: (N,) file name of the row's MVNX arm recording (relative to the recording's folder), or "".
        human_joints: optional (N, 20) [rad] true joint angles of the synthetic human hand (not in real data).
        tracking_confidence: optional (N, 6) in [0, 1], the RGB-D tracker's confidence in each fingertip
            (FINGERTIP_NAMES order) and in the palm (``synergrasp track``); 0 where it saw nothing.
    """

    object_spec: tuple[str, ...]
    object_family: tuple[str, ...]
    object_dimensions: np.ndarray
    grasp_type: tuple[str, ...]
    fingertips: np.ndarray
    palm_position: np.ndarray
    palm_quaternion: np.ndarray
    subject: np.ndarray
    hand_length: np.ndarray
    object_position_global: np.ndarray
    object_quaternion_global: np.ndarray
    arm_recording: tuple[str, ...]
    human_joints: np.ndarray | None = None
    tracking_confidence: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(self.object_spec)
        shapes = {
            "object_dimensions": (n, 3),
            "fingertips": (n, len(FINGERTIP_NAMES), 3),
            "palm_position": (n, 3),
            "palm_quaternion": (n, 4),
            "subject": (n,),
            "hand_length": (n,),
            "object_position_global": (n, 3),
            "object_quaternion_global": (n, 4),
        }
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise InvalidParameterError(
                    f"The {name!r} parameter must have shape {shape}. Got shape {np.shape(getattr(self, name))} instead."
                )
        for name in ("object_family", "grasp_type", "arm_recording"):
            if len(getattr(self, name)) != n:
                raise InvalidParameterError(f"The {name!r} parameter must have {n} entries. Got {len(getattr(self, name))} instead.")
        unknown = sorted(set(self.grasp_type) - set(GRASP_TYPES))
        if unknown:
            raise InvalidParameterError(f"The 'grasp_type' parameter must hold only {', '.join(GRASP_TYPES)}. Got {unknown[0]!r} instead.")
        if self.human_joints is not None and np.shape(self.human_joints)[0] != n:
            raise InvalidParameterError(f"The 'human_joints' parameter must have {n} rows. Got shape {np.shape(self.human_joints)} instead.")
        if self.tracking_confidence is not None and np.shape(self.tracking_confidence) != (n, len(FINGERTIP_NAMES) + 1):
            raise InvalidParameterError(f"The 'tracking_confidence' parameter must have shape "
                                        f"{(n, len(FINGERTIP_NAMES) + 1)}. Got {np.shape(self.tracking_confidence)} "
                                        "instead.")

    def __len__(self) -> int:
        return len(self.object_spec)

    def select(self, rows: list[int] | np.ndarray) -> HandRecording:
        """The rows ``rows`` (integer indices, in that order)."""
        return concatenate_recordings([self], rows)


def concatenate_recordings(parts: list[HandRecording], rows: list[int] | np.ndarray | None = None) -> HandRecording:
    """The rows of ``parts`` one after another (optional fields kept only when every part has them), then the rows
    ``rows`` of that (default: all)."""
    values = {}
    for item in fields(HandRecording):
        columns = [getattr(part, item.name) for part in parts]
        if any(column is None for column in columns):
            values[item.name] = None
            continue
        if isinstance(columns[0], tuple):
            joined = tuple(x for column in columns for x in column)
            values[item.name] = joined if rows is None else tuple(joined[row] for row in rows)
        else:
            joined = np.concatenate([np.asarray(column) for column in columns])
            values[item.name] = joined if rows is None else joined[np.asarray(rows, dtype=np.int64)]
    return HandRecording(**values)
