"""Xsens MVNX arm recordings (XML, namespace ``http://www.xsens.com/mvn/mvnx``): :func:`read_mvnx`, :func:`write_mvnx`.

What is read (the format facts of ../shared/methods.md), from MVNX versions 3 and 4 as MVN Analyze and Animate
export them, with the namespace or without it: ``mvnx/mvn`` (the software's ``version``), ``mvnx/subject``
(attributes ``label``, ``frameRate``, ``segmentCount``) with ``segments/segment`` (``label``, ``id``), the finger
segments of glove recordings (``fingerTrackingSegmentsLeft`` / ``Right``) and ``frames/frame`` elements. Each frame
has ``time`` [ms], ``index`` and ``type``; an ``orientation`` element with 4 numbers per segment (quaternion, scalar
first, segment to global), a ``position`` element with 3 per segment (global frame, z up, [m]) and, with gloves,
``orientationFingersLeft`` / ``positionFingersLeft`` (and ``Right``) for the finger segments. Frames of type
``normal`` are motion; every other type is calibration (``identity``, ``tpose``, ``tpose-isb``, ``npose``, ... MVN
writes several before the motion), counted by type and skipped. Other elements (sensors, joints, joint angles,
centre of mass, velocities, points, ...) are ignored. The parser is strict about what it reads: a file that is not
XML, in another namespace, of another MVNX version, or whose frames do not hold the stated numbers raises a one-line
FileFormatError naming the file.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from synergrasp.atomic import atomic_open
from synergrasp.errors import FileFormatError, InvalidParameterError, NotFoundError

MVNX_NAMESPACE = "http://www.xsens.com/mvn/mvnx"
MVNX_VERSION = "4"
MVNX_VERSIONS = ("3", "4")
"""MVNX format versions read (MVN 2017 and later write 4; earlier releases 3)."""
MOTION_FRAME = "normal"
"""The frame type of motion; frames of any other type are calibration."""
HANDS = ("Left", "Right")


@dataclass(frozen=True)
class FingerTrack:
    """The finger segments of one glove (MVN's finger tracking) over the recording's F normal frames.

    Attributes:
        segments: (S,) finger segment labels (``LeftCarpus``, ``LeftFirstMC``, ...), in the file's order.
        orientation: (F, S, 4) unit quaternions (w, x, y, z), segment to global.
        position: (F, S, 3) [m] segment origins in the global frame.
    """

    segments: tuple[str, ...]
    orientation: np.ndarray
    position: np.ndarray


@dataclass(frozen=True)
class MvnxRecording:
    """An MVNX recording: F normal frames of S segments.

    Attributes:
        segments: (S,) segment labels (T8, RightUpperArm, ...), in the file's order.
        frame_rate: [Hz].
        time: (F,) [ms] frame times.
        index: (F,) int frame indices.
        orientation: (F, S, 4) unit quaternions (w, x, y, z), segment frame to global frame.
        position: (F, S, 3) [m] segment origins in the global frame.
        subject: the subject label.
        comment: free text (the synthetic demonstrator names the grasp here).
        calibration: frames skipped, by type (``{"identity": 1, "tpose": 1, "tpose-isb": 1}``).
        version: the MVNX format version; software: the MVN release that wrote it (``mvn`` element), "" if unsaid.
        fingers: glove finger segments by hand (``"Left"``, ``"Right"``), when the recording has them.
    """

    segments: tuple[str, ...]
    frame_rate: float
    time: np.ndarray
    index: np.ndarray
    orientation: np.ndarray
    position: np.ndarray
    subject: str = ""
    comment: str = ""
    calibration: dict[str, int] = field(default_factory=dict)
    version: str = MVNX_VERSION
    software: str = ""
    fingers: dict[str, FingerTrack] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n_frames, n_segments = len(self.time), len(self.segments)
        for name, shape in (("index", (n_frames,)), ("orientation", (n_frames, n_segments, 4)),
                            ("position", (n_frames, n_segments, 3))):
            if np.shape(getattr(self, name)) != shape:
                raise InvalidParameterError(
                    f"The {name!r} parameter must have shape {shape}. Got shape {np.shape(getattr(self, name))} instead."
                )
        if len(set(self.segments)) != n_segments:
            raise InvalidParameterError(f"The 'segments' parameter must hold distinct labels. Got {self.segments} instead.")

    @property
    def frames(self) -> int:
        """Number of normal frames F."""
        return len(self.time)

    @property
    def duration(self) -> float:
        """[s] from the first normal frame to the last."""
        return float(self.time[-1] - self.time[0]) / 1000.0 if len(self.time) else 0.0

    def window(self, start: float, end: float) -> MvnxRecording:
        """The normal frames from ``start`` to ``end`` [s] after the first one (inclusive); InvalidParameterError when
        that holds fewer than 2 frames."""
        elapsed = (self.time - self.time[0]) / 1000.0
        keep = (elapsed >= start - 1e-9) & (elapsed <= end + 1e-9)
        if keep.sum() < 2:
            raise InvalidParameterError(f"The window [{start:g}, {end:g}] s must hold at least 2 frames of the "
                                        f"recording ({self.duration:g} s long). Got {int(keep.sum())} instead.")
        fingers = {hand: FingerTrack(track.segments, track.orientation[keep], track.position[keep])
                   for hand, track in self.fingers.items()}
        return replace(self, time=self.time[keep], index=self.index[keep], orientation=self.orientation[keep],
                       position=self.position[keep], fingers=fingers)

    def segment(self, label: str) -> int:
        """Index of segment ``label``."""
        try:
            return self.segments.index(label)
        except ValueError:
            raise NotFoundError("segment", label, self.segments) from None


def _numbers(values: np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(values))


def write_mvnx(path: str | os.PathLike[str], recording: MvnxRecording) -> None:
    """Write ``recording`` as MVNX atomically; numbers are written with full precision (a read-back is identical)."""
    ET.register_namespace("", MVNX_NAMESPACE)
    tag = lambda name: f"{{{MVNX_NAMESPACE}}}{name}"  # noqa: E731
    root = ET.Element(tag("mvnx"), {"version": MVNX_VERSION})
    ET.SubElement(root, tag("mvn"), {"version": "synergrasp", "build": "synthetic"})
    ET.SubElement(root, tag("comment")).text = recording.comment
    subject = ET.SubElement(root, tag("subject"), {
        "label": recording.subject,
        "frameRate": repr(float(recording.frame_rate)),
        "segmentCount": str(len(recording.segments)),
    })
    segments = ET.SubElement(subject, tag("segments"))
    for k, label in enumerate(recording.segments):
        ET.SubElement(segments, tag("segment"), {"label": label, "id": str(k + 1)})
    frames = ET.SubElement(subject, tag("frames"), {"segmentCount": str(len(recording.segments))})
    for f in range(recording.frames):
        frame = ET.SubElement(frames, tag("frame"), {
            "time": repr(float(recording.time[f])), "index": str(int(recording.index[f])), "type": "normal",
        })
        ET.SubElement(frame, tag("orientation")).text = _numbers(recording.orientation[f])
        ET.SubElement(frame, tag("position")).text = _numbers(recording.position[f])
    ET.indent(root)
    with atomic_open(path, "wb") as stream:
        ET.ElementTree(root).write(stream, encoding="UTF-8", xml_declaration=True)


def _fail(path: Path, problem: str) -> FileFormatError:
    return FileFormatError(f"{path}: not a valid MVNX file: {' '.join(problem.split())}")


def _float(path: Path, element: ET.Element, name: str) -> float:
    text = element.get(name)
    try:
        value = float(text)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise _fail(path, f"<{element.tag.split('}')[-1]}> attribute {name!r} must be a number, got {text!r}") from None
    if not np.isfinite(value):
        raise _fail(path, f"<{element.tag.split('}')[-1]}> attribute {name!r} must be finite, got {text!r}")
    return value


def _vector(path: Path, frame: ET.Element, tag: str, count: int, where: str) -> np.ndarray:
    name = tag.split("}")[-1]
    element = frame.find(tag)
    if element is None or element.text is None:
        raise _fail(path, f"{where} has no <{name}> numbers")
    try:
        values = np.array(element.text.split(), dtype=np.float64)
    except ValueError:
        raise _fail(path, f"{where} <{name}> holds something that is not a number") from None
    if values.size != count:
        raise _fail(path, f"{where} <{name}> holds {values.size} numbers, expected {count}")
    if not np.all(np.isfinite(values)):
        raise _fail(path, f"{where} <{name}> holds non-finite numbers")
    return values


def _quaternions(path: Path, frame: ET.Element, tag: str, count: int, where: str) -> np.ndarray:
    quaternions = _vector(path, frame, tag, 4 * count, where).reshape(-1, 4)
    if np.any(np.abs(np.linalg.norm(quaternions, axis=1) - 1) > 1e-3):
        raise _fail(path, f"{where} <{tag.split('}')[-1]}> holds quaternions that are not of unit norm")
    return quaternions


def _labels(path: Path, elements: list[ET.Element], where: str) -> tuple[str, ...]:
    labels = tuple(element.get("label") or "" for element in elements)
    if "" in labels or len(set(labels)) != len(labels):
        raise _fail(path, f"<{where}> must list segments with distinct, non-empty labels")
    return labels


def read_mvnx(path: str | os.PathLike[str]) -> MvnxRecording:
    """Read the normal frames of an MVNX file (the first subject), and what else it says (see the module docstring).

    Raises:
        FileFormatError: a missing or unreadable file, malformed XML, another namespace or MVNX version, missing
            elements, or frames whose orientation / position do not hold 4 / 3 numbers per segment (or non-unit
            quaternions).
    """
    path = Path(path)
    if not path.is_file():
        raise FileFormatError(f"{path}: no such file")
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, LookupError, UnicodeError) as error:  # LookupError: an encoding Python does not know
        raise _fail(path, f"malformed XML ({error})") from None
    except OSError as error:
        raise _fail(path, f"cannot be read ({error.strerror or error})") from None
    namespace = root.tag[1:].partition("}")[0] if root.tag.startswith("{") else ""
    if root.tag.rpartition("}")[2] != "mvnx" or namespace not in ("", MVNX_NAMESPACE):
        raise _fail(path, f"root element is {root.tag!r}, expected 'mvnx' (namespace {MVNX_NAMESPACE} or none)")
    tag = (lambda name: f"{{{namespace}}}{name}") if namespace else (lambda name: name)  # noqa: E731
    version = root.get("version", "")
    if version not in MVNX_VERSIONS:
        raise _fail(path, f"MVNX version {version!r}; versions {' and '.join(MVNX_VERSIONS)} are read")
    subject = root.find(tag("subject"))
    if subject is None:
        raise _fail(path, "no <subject> element")
    frame_rate = _float(path, subject, "frameRate")
    if frame_rate <= 0:
        raise _fail(path, f"frameRate must be positive, got {frame_rate}")
    labels = _labels(path, subject.findall(f"{tag('segments')}/{tag('segment')}"), "segments")
    if not labels:
        raise _fail(path, "<segments> lists no segments")
    count = subject.get("segmentCount")
    if count is not None and count != str(len(labels)):
        raise _fail(path, f"segmentCount is {count} but {len(labels)} segments are listed")
    finger_labels = {hand: _labels(path, subject.findall(f"{tag(f'fingerTrackingSegments{hand}')}/{tag('segment')}"),
                                   f"fingerTrackingSegments{hand}") for hand in HANDS}
    finger_labels = {hand: names for hand, names in finger_labels.items() if names}
    frames_element = subject.find(tag("frames"))
    if frames_element is None:
        raise _fail(path, "no <frames> element")
    times, indices, orientations, positions = [], [], [], []
    finger_frames: dict[str, tuple[list, list]] = {hand: ([], []) for hand in finger_labels}
    calibration: dict[str, int] = {}
    for k, frame in enumerate(frames_element.findall(tag("frame"))):
        kind = frame.get("type", MOTION_FRAME)
        if kind != MOTION_FRAME:
            calibration[kind] = calibration.get(kind, 0) + 1
            continue
        where = f"frame {k}"
        times.append(_float(path, frame, "time"))
        index = frame.get("index", "")
        if not index.lstrip("-").isdigit():
            raise _fail(path, f"{where} index must be an integer, got {index!r}")
        indices.append(int(index))
        orientations.append(_quaternions(path, frame, tag("orientation"), len(labels), where))
        positions.append(_vector(path, frame, tag("position"), 3 * len(labels), where).reshape(-1, 3))
        for hand, names in finger_labels.items():
            finger_frames[hand][0].append(_quaternions(path, frame, tag(f"orientationFingers{hand}"), len(names),
                                                       where))
            finger_frames[hand][1].append(
                _vector(path, frame, tag(f"positionFingers{hand}"), 3 * len(names), where).reshape(-1, 3))
    if not times:
        raise _fail(path, "no normal frames")
    time = np.array(times)
    if np.any(np.diff(time) < 0):
        raise _fail(path, "frame times decrease")
    comment = root.find(tag("comment"))
    software = root.find(tag("mvn"))
    return MvnxRecording(
        segments=labels,
        frame_rate=frame_rate,
        time=time,
        index=np.array(indices, dtype=np.int64),
        orientation=np.array(orientations),
        position=np.array(positions),
        subject=subject.get("label", ""),
        comment="" if comment is None or comment.text is None else comment.text,
        calibration=calibration,
        version=version,
        software="" if software is None else software.get("version", ""),
        fingers={hand: FingerTrack(names, np.array(finger_frames[hand][0]), np.array(finger_frames[hand][1]))
                 for hand, names in finger_labels.items()},
    )
