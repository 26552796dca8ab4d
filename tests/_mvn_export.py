"""Test fixture: an MVNX file with the structure of a real MVN Analyze export (MVN 2019 and later), around the motion of
a recording: the full 23-segment body with points, sensors, joints, ergonomic joint angles, glove finger segments,
foot contacts, calibration frames of every type MVN writes before the motion (identity, tpose, tpose-isb, npose),
and per frame the velocities, accelerations, sensor data, joint angles and centre of mass that a reader must skip.
Version 3 files (MVN before 2017) are written without the finger elements, as those releases did."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from synergrasp.demonstration.mvnx import MVNX_NAMESPACE, MvnxRecording

MVN_SEGMENTS = ("Pelvis", "L5", "L3", "T12", "T8", "Neck", "Head", "RightShoulder", "RightUpperArm", "RightForeArm",
                "RightHand", "LeftShoulder", "LeftUpperArm", "LeftForeArm", "LeftHand", "RightUpperLeg",
                "RightLowerLeg", "RightFoot", "RightToe", "LeftUpperLeg", "LeftLowerLeg", "LeftFoot", "LeftToe")
"""MVN's full-body segments, in the order its exports list them."""
CALIBRATION_TYPES = ("identity", "tpose", "tpose-isb", "npose")
FINGER_PARTS = ("Carpus", "FirstMC", "FirstPP", "FirstDP", "SecondMC", "SecondPP", "SecondMP", "SecondDP", "ThirdMC",
                "ThirdPP", "ThirdMP", "ThirdDP", "FourthMC", "FourthPP", "FourthMP", "FourthDP", "FifthMC", "FifthPP",
                "FifthMP", "FifthDP")
SENSORS = 17
JOINTS = 22


def _numbers(values) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(values))


def finger_segments(hand: str) -> tuple[str, ...]:
    return tuple(f"{hand}{part}" for part in FINGER_PARTS)


def write_mvn_export(path: Path, recording: MvnxRecording, *, version: str = "4", namespace: bool = True) -> Path:
    """``recording``'s segments (a subset of MVN_SEGMENTS) placed among the full body, the others and the fingers
    at fixed poses; returns the path."""
    fingers = version == "4"
    rng = np.random.default_rng(7)
    frames = recording.frames

    def fixed_quaternions(count: int) -> np.ndarray:
        q = rng.normal(size=(count, 4))
        return q / np.linalg.norm(q, axis=1, keepdims=True)

    orientation = np.broadcast_to(fixed_quaternions(len(MVN_SEGMENTS)), (frames, len(MVN_SEGMENTS), 4)).copy()
    position = np.broadcast_to(rng.uniform(-1, 1, (len(MVN_SEGMENTS), 3)), (frames, len(MVN_SEGMENTS), 3)).copy()
    for k, label in enumerate(recording.segments):
        orientation[:, MVN_SEGMENTS.index(label)] = recording.orientation[:, k]
        position[:, MVN_SEGMENTS.index(label)] = recording.position[:, k]
    hands = {hand: (fixed_quaternions(len(FINGER_PARTS)), rng.uniform(-1, 1, (len(FINGER_PARTS), 3)))
             for hand in ("Left", "Right")} if fingers else {}

    def segment_list(tag: str, labels: tuple[str, ...]) -> str:
        items = "".join(f'<segment label="{label}" id="{k + 1}"><points><point label="p{label}Origin">'
                        f"<pos_b>0 0 0</pos_b></point></points></segment>" for k, label in enumerate(labels))
        return f"<{tag}>{items}</{tag}>"

    def frame(kind: str, f: int) -> str:
        motion = kind == "normal"
        head = (f'<frame time="{float(recording.time[f])!r}" index="{recording.index[f]}" tc="00:00:00:{f:02d}" '
                f'ms="{1550000000000 + int(recording.time[f])}" type="normal">' if motion else
                f'<frame time="0" index="" tc="" ms="" type="{kind}">')
        body = f"<orientation>{_numbers(orientation[f])}</orientation><position>{_numbers(position[f])}</position>"
        if motion:
            body += "".join(f"<{name}>{_numbers(np.zeros(count))}</{name}>" for name, count in (
                ("velocity", 69), ("acceleration", 69), ("angularVelocity", 69), ("angularAcceleration", 69),
                ("footContacts", 4), ("sensorFreeAcceleration", 3 * SENSORS), ("sensorMagneticField", 3 * SENSORS),
                ("sensorOrientation", 4 * SENSORS), ("jointAngle", 3 * JOINTS), ("jointAngleXZY", 3 * JOINTS),
                ("jointAngleErgo", 36), ("centerOfMass", 9)))
        for hand, (q, p) in hands.items():
            body += (f"<orientationFingers{hand}>{_numbers(q)}</orientationFingers{hand}>"
                     f"<positionFingers{hand}>{_numbers(p)}</positionFingers{hand}>")
            if motion:
                body += f"<jointAngleFingers{hand}>{_numbers(np.zeros(3 * 19))}</jointAngleFingers{hand}>"
        return head + body + "</frame>"

    root_attrs = f'version="{version}"' + (f' xmlns="{MVNX_NAMESPACE}" xmlns:xsi="http://www.w3.org/2001/'
                                           f'XMLSchema-instance"' if namespace else "")
    sensors = "".join(f'<sensor label="{label}"/>' for label in MVN_SEGMENTS[:SENSORS])
    joints = "".join(f'<joint label="j{k}"><connector1>{MVN_SEGMENTS[k]}/j{k}</connector1>'
                     f"<connector2>{MVN_SEGMENTS[k + 1]}/j{k}</connector2></joint>" for k in range(JOINTS))
    finger_parts = "".join(segment_list(f"fingerTrackingSegments{hand}", finger_segments(hand)) for hand in hands)
    frames_text = "".join(frame(kind, 0) for kind in CALIBRATION_TYPES) + "".join(frame("normal", f)
                                                                                  for f in range(frames))
    text = (f'<?xml version="1.0" encoding="UTF-8" standalone="no" ?>\n<mvnx {root_attrs}>'
            f'<mvn version="2019.0.0" build="Version 2019.0.0. Build 4004. Date 2019-02-12." />'
            f'<comment>{recording.comment}</comment><securityCode code="0123456789"/>'
            f'<subject label="{recording.subject}" torsoColor="#ea6852" frameRate="{float(recording.frame_rate)!r}" '
            f'segmentCount="{len(MVN_SEGMENTS)}" recDate="Tue Feb 12 10:00:00.000 2019" '
            f'configuration="FullBody" userScenario="noLevel" processingQuality="HD">'
            f"{segment_list('segments', MVN_SEGMENTS)}<sensors>{sensors}</sensors><joints>{joints}</joints>"
            f'<ergonomicJointAngles><ergonomicJointAngle label="T8_Head" parentSegment="T8" childSegment="Head"/>'
            f"</ergonomicJointAngles>{finger_parts}"
            f'<footContactDefinition><contactDefinition index="0" label="LeftFoot_Heel"/></footContactDefinition>'
            f'<frames segmentCount="{len(MVN_SEGMENTS)}" sensorCount="{SENSORS}" jointCount="{JOINTS}">'
            f"{frames_text}</frames></subject></mvnx>\n")
    path.write_text(text)
    return path
