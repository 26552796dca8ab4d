"""Xsens MVNX arm recordings (XML, namespace ``http://www.xsens.com/mvn/mvnx``): :func:`read_mvnx`, :func:`write_mvnx`.

What is read (the format facts of ../shared/methods.md): ``mvnx/subject`` (attributes ``label``, ``frameRate``,
``segmentCount``) with ``segments/segment`` (``label``, ``id``) and ``frames/frame`` elements; each frame has
``time`` [ms], ``index`` and ``type`` (normal | tpose | npose | identity), an ``orientation`` element with 4 numbers
per segment (quaternion, scalar first, segment to global) and a ``position`` element with 3 per segment (global
frame, z up, [m]). Only ``normal`` frames are motion; calibration frames are counted and skipped. Other elements
(sensors, joints, velocities, ...) are ignored on reading. The parser is strict: a file that is not XML, not in the
MVNX namespace, or whose frames do not hold the stated numbers raises a one-line FileFormatError naming the file.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from synergrasp.atomic import atomic_open
from synergrasp.errors import FileFormatError, InvalidParameterError, NotFoundError

MVNX_NAMESPACE = "http://www.xsens.com/mvn/mvnx"
MVNX_VERSION = "4"
FRAME_TYPES = ("normal", "tpose", "npose", "identity")
_NS = {"m": MVNX_NAMESPACE}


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
    """

    segments: tuple[str, ...]
    frame_rate: float
    time: np.ndarray
    index: np.ndarray
    orientation: np.ndarray
    position: np.ndarray
    subject: str = ""
    comment: str = ""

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


def _vector(path: Path, frame: ET.Element, name: str, count: int, where: str) -> np.ndarray:
    element = frame.find(f"m:{name}", _NS)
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


def read_mvnx(path: str | os.PathLike[str]) -> MvnxRecording:
    """Read the normal frames of an MVNX file (the first subject).

    Raises:
        FileFormatError: a missing or unreadable file, malformed XML, another namespace, missing elements, or frames
            whose orientation / position do not hold 4 / 3 numbers per segment (or non-unit quaternions).
    """
    path = Path(path)
    if not path.is_file():
        raise FileFormatError(f"{path}: no such file")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as error:
        raise _fail(path, f"malformed XML ({error})") from None
    if root.tag != f"{{{MVNX_NAMESPACE}}}mvnx":
        raise _fail(path, f"root element is {root.tag!r}, expected 'mvnx' in namespace {MVNX_NAMESPACE}")
    subject = root.find("m:subject", _NS)
    if subject is None:
        raise _fail(path, "no <subject> element")
    frame_rate = _float(path, subject, "frameRate")
    if frame_rate <= 0:
        raise _fail(path, f"frameRate must be positive, got {frame_rate}")
    segment_elements = subject.findall("m:segments/m:segment", _NS)
    labels = tuple(s.get("label") or "" for s in segment_elements)
    if not labels or "" in labels or len(set(labels)) != len(labels):
        raise _fail(path, "<segments> must list segments with distinct, non-empty labels")
    count = subject.get("segmentCount")
    if count is not None and count != str(len(labels)):
        raise _fail(path, f"segmentCount is {count} but {len(labels)} segments are listed")
    frames_element = subject.find("m:frames", _NS)
    if frames_element is None:
        raise _fail(path, "no <frames> element")
    times, indices, orientations, positions = [], [], [], []
    for k, frame in enumerate(frames_element.findall("m:frame", _NS)):
        kind = frame.get("type", "normal")
        if kind not in FRAME_TYPES:
            raise _fail(path, f"frame {k} has type {kind!r}; expected one of {', '.join(FRAME_TYPES)}")
        if kind != "normal":
            continue
        where = f"frame {k}"
        times.append(_float(path, frame, "time"))
        index = frame.get("index", "")
        if not index.lstrip("-").isdigit():
            raise _fail(path, f"{where} index must be an integer, got {index!r}")
        indices.append(int(index))
        quaternions = _vector(path, frame, "orientation", 4 * len(labels), where).reshape(-1, 4)
        if np.any(np.abs(np.linalg.norm(quaternions, axis=1) - 1) > 1e-3):
            raise _fail(path, f"{where} <orientation> holds quaternions that are not of unit norm")
        orientations.append(quaternions)
        positions.append(_vector(path, frame, "position", 3 * len(labels), where).reshape(-1, 3))
    if not times:
        raise _fail(path, "no normal frames")
    time = np.array(times)
    if np.any(np.diff(time) < 0):
        raise _fail(path, "frame times decrease")
    comment = root.find("m:comment", _NS)
    return MvnxRecording(
        segments=labels,
        frame_rate=frame_rate,
        time=time,
        index=np.array(indices, dtype=np.int64),
        orientation=np.array(orientations),
        position=np.array(positions),
        subject=subject.get("label", ""),
        comment="" if comment is None or comment.text is None else comment.text,
    )
