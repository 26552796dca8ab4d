"""A demonstration folder: the grasps a person showed, each a hand recording paired with an arm recording.

Two layouts:

* ours (``synergrasp demonstrate``): ``hand_demonstrations.h5``, whose rows name their MVNX arm recording
  (``arm_recording``, relative to the folder), each used whole;
* a real session's, where hand and arm come from different recordings: a manifest ``demonstrations.toml`` pairs
  them, one ``[[demonstration]]`` table per grasp::

      [[demonstration]]
      object = "cylinder:diameter=0.06,height=0.2"   # the object spec (must match the hand file's row, if it has one)
      grasp = "power"                                # power | precision | lateral
      hand = "hand/session2.h5"                      # a hand demonstration file, relative to the folder
      hand_row = 3                                   # its row (default 0)
      arm = "arm/take7.mvnx"                         # the MVNX reach, relative to the folder
      window = [1.5, 4.0]                            # [s] after its first frame (default: all of it)

Whichever the layout, the two must show the same grasp: the arm recording's palm at the end of its window (the
``RightHand`` segment carrying the human hand model's palm) and the hand recording's palm (in the global frame
through the object's global pose) must lie within :data:`PALM_AGREEMENT` of each other. Pairs that do not are all
named in one error rather than mapped silently.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from synergrasp.demonstration.human_arm import palm_in_hand
from synergrasp.demonstration.mvnx import MvnxRecording, read_mvnx
from synergrasp.errors import FileFormatError, InvalidParameterError
from synergrasp.io.demonstration import read_hand_recording
from synergrasp.io.recording import GRASP_TYPES, HandRecording, concatenate_recordings
from synergrasp.spatial import quat_to_matrix

HAND_FILE = "hand_demonstrations.h5"
MANIFEST_FILE = "demonstrations.toml"
PALM_AGREEMENT = 0.05
"""[m] largest distance between the arm recording's and the hand recording's palm for one demonstration."""
ARM_HAND_SEGMENT = "RightHand"


@dataclass(frozen=True)
class Demonstrations:
    """The N demonstrations of a folder.

    Attributes:
        hand: the hand recordings, one row per demonstration (``arm_recording`` names each row's arm file).
        arms: (N,) the arm recordings, cut to their windows.
        palm_disagreement: (N,) [m] distance between the arm's and the hand's palm (see the module docstring).
    """

    hand: HandRecording
    arms: tuple[MvnxRecording, ...]
    palm_disagreement: np.ndarray


def _manifest(directory: Path) -> tuple[HandRecording, tuple[MvnxRecording, ...]]:
    path = directory / MANIFEST_FILE
    try:
        entries = tomllib.loads(path.read_text()).get("demonstration", [])
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise FileFormatError(f"{path}: not a valid TOML manifest ({error})") from None
    if not isinstance(entries, list) or not entries:
        raise FileFormatError(f"{path}: the manifest lists no [[demonstration]]")
    hands, arms, files = [], [], {}
    for number, entry in enumerate(entries, start=1):
        where = f"{path}: demonstration {number}"
        missing = [key for key in ("object", "grasp", "hand", "arm") if key not in entry]
        if missing:
            raise FileFormatError(f"{where} has no {', '.join(missing)}")
        if entry["grasp"] not in GRASP_TYPES:
            raise FileFormatError(f"{where}: grasp must be one of {', '.join(GRASP_TYPES)}, got {entry['grasp']!r}")
        hand_path = directory / entry["hand"]
        if hand_path not in files:
            files[hand_path] = read_hand_recording(hand_path)
        row = entry.get("hand_row", 0)
        if not isinstance(row, int) or not 0 <= row < len(files[hand_path]):
            raise FileFormatError(f"{where}: hand_row {row!r} is not a row of {hand_path} "
                                  f"({len(files[hand_path])} rows)")
        hand = files[hand_path].select([row])
        if hand.object_spec[0] and hand.object_spec[0] != entry["object"]:
            raise FileFormatError(f"{where}: the hand file's row is of {hand.object_spec[0]!r}, the manifest says "
                                  f"{entry['object']!r}")
        hands.append(replace(hand, object_spec=(entry["object"],), grasp_type=(entry["grasp"],),
                             arm_recording=(entry["arm"],)))
        arm = read_mvnx(directory / entry["arm"])
        if "window" in entry:
            window = entry["window"]
            if not (isinstance(window, list) and len(window) == 2 and all(isinstance(v, (int, float)) for v in window)
                    and window[0] < window[1]):
                raise FileFormatError(f"{where}: window must be [start, end] in seconds, got {window!r}")
            try:
                arm = arm.window(float(window[0]), float(window[1]))
            except InvalidParameterError as error:
                raise FileFormatError(f"{where}: {error}") from None
        arms.append(arm)
    return concatenate_recordings(hands), tuple(arms)


def palm_disagreement(hand: HandRecording, arms: tuple[MvnxRecording, ...]) -> np.ndarray:
    """(N,) [m] distance between each arm recording's palm at its last frame and its hand recording's palm, both in
    the global frame."""
    object_rotation = quat_to_matrix(hand.object_quaternion_global)
    hand_palm = hand.object_position_global + np.einsum("nij,nj->ni", object_rotation, hand.palm_position)
    arm_palm = np.empty_like(hand_palm)
    for row, (arm, hand_length) in enumerate(zip(arms, hand.hand_length)):
        segment = arm.segment(ARM_HAND_SEGMENT)
        offset, _ = palm_in_hand(float(hand_length))
        arm_palm[row] = arm.position[-1, segment] + quat_to_matrix(arm.orientation[-1, segment]) @ offset
    return np.linalg.norm(arm_palm - hand_palm, axis=1)


def read_demonstrations(directory: str | Path, tolerance: float = PALM_AGREEMENT) -> Demonstrations:
    """The demonstrations of a folder in either layout (see the module docstring); FileFormatError naming every
    pair whose palms lie farther apart than ``tolerance`` [m], and for a folder that is neither layout."""
    directory = Path(directory)
    if (directory / MANIFEST_FILE).is_file():
        hand, arms = _manifest(directory)
    elif (directory / HAND_FILE).is_file():
        hand = read_hand_recording(directory / HAND_FILE)
        for name in hand.arm_recording:
            if not name:
                raise FileFormatError(f"{directory / HAND_FILE}: a grasp names no arm recording")
        arms = tuple(read_mvnx(directory / name) for name in hand.arm_recording)
    else:
        raise FileFormatError(f"{directory}: neither {HAND_FILE} nor {MANIFEST_FILE} is there")
    disagreement = palm_disagreement(hand, arms)
    bad = np.flatnonzero(disagreement > tolerance)
    if len(bad):
        named = "; ".join(f"{k + 1} ({hand.arm_recording[k]}: {disagreement[k]:.3f} m)" for k in bad[:10])
        more = f" and {len(bad) - 10} more" if len(bad) > 10 else ""
        raise FileFormatError(f"{directory}: {len(bad)} of {len(hand)} demonstrations have arm and hand palms more "
                              f"than {tolerance:g} m apart, not the same grasp: {named}{more}")
    return Demonstrations(hand, arms, disagreement)
