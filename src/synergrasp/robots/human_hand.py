"""A right human hand of 20 DoF as MJCF, generated for a hand length HL: :func:`human_hand_xml`.

The shipped ``models/human_hand.xml`` is ``human_hand_xml()`` at the default HL = 0.19 m (a test keeps the two equal).
Regenerate it with ``python -c "from synergrasp.robots import human_hand; human_hand.write_default_model()"``.

Numbers come from ../shared/robots.md, section "Human hand": segment lengths as fractions of HL (Buchholz et al. 1992,
unverified) and joint ranges in degrees. Proxies chosen here (not measured) are marked *proxy* below: knuckle spacing,
phalanx radii, palm box, tissue density, thumb direction and pronation, gains, armature, damping, torque limit.

Hand frame (the root body ``hand``, origin at the wrist centre): +x radial (toward the thumb), +y distal (along the
middle finger), +z palmar (out of the palm). Right-handed for a right hand.

- Fingers (index, middle, ring, little): each digit starts at its own point on the wrist line (x_k, 0, 0) and at
  q = 0 runs straight along +y: MCP at (x_k, metacarpal, 0), then the proximal, middle and distal phalanges; the
  metacarpal is part of the palm (rigid). Joints per finger: ``<f>_mcp_abd`` (axis -z: positive turns the finger
  toward the thumb, so robots.md's "index -15..40, little -40..30" read as radial-positive), ``<f>_mcp``, ``<f>_pip``,
  ``<f>_dip`` (axis +x: positive flexes toward the palm).
- Thumb: a straight ray from the wrist centre at q = 0, THUMB_ANGLE_DEG radial of +y and lifted THUMB_ELEVATION_DEG
  out of the palm plane (palmar), so at rest it stands in front of the palm as a human thumb does: CMC at 0.118 HL,
  then metacarpal, proximal and distal phalanges. ``thumb_cmc_flex`` (axis +z of the thumb frame: positive
  swings the thumb across the palm toward the little finger), ``thumb_cmc_abd`` (axis +x of the thumb frame: positive
  lifts it further palmar), then ``thumb_mcp`` and ``thumb_ip`` flex about an axis pronated by THUMB_PRONATION_DEG
  about the thumb's long axis, so the thumb pad faces the fingers and flexion curls the tip toward the index and
  middle pads (opposition). With the thumb in the palm plane and the pad turned only partly, the closing thumb swept
  under a held object instead of opposing the fingers, and no grasp of a sphere held in front of the palm closed.
- No couplings: each of the 20 joints has its own position actuator, ctrlrange = its range.

Sites (all on collision surfaces, +z the outward normal; see the model contract): ``palm`` at the centre of the palm
box's palmar face (+z palmar, the approach axis); ``<digit>_tip`` at the end of each distal capsule (+z distal);
pads ``<digit>_<phalanx>_pad`` at the middle of each phalanx on its palmar side; ``palm_pad_0..5`` on the palm face.
Collision: contype="0" conaffinity="1" (collides with objects, never with itself), as in the other built-in robots.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from synergrasp._validation import check_positive
from synergrasp.errors import InvalidParameterError
from synergrasp.spatial import axis_angle_quat, quat_multiply

DEFAULT_HAND_LENGTH = 0.19
"""Default hand length HL (wrist crease to middle fingertip) [m]."""

HAND_LENGTH_RANGE = (0.1, 0.3)
"""Accepted hand lengths [m]."""

FINGERS = ("index", "middle", "ring", "little")
DIGITS = ("thumb", *FINGERS)

SEGMENT_RATIOS: dict[str, tuple[float, float, float, float]] = {
    # fraction of HL: fingers (metacarpal = wrist to MCP, proximal, middle, distal = DIP to tip);
    # thumb (wrist to CMC, metacarpal, proximal, distal = IP to tip). robots.md.
    "thumb": (0.118, 0.251, 0.196, 0.158),
    "index": (0.463, 0.245, 0.143, 0.097),
    "middle": (0.446, 0.266, 0.170, 0.108),
    "ring": (0.421, 0.244, 0.165, 0.107),
    "little": (0.414, 0.204, 0.117, 0.093),
}

_FINGER_ABDUCTION_DEG = {
    "index": (-15.0, 40.0),
    "middle": (-20.0, 20.0),
    "ring": (-20.0, 20.0),
    "little": (-40.0, 30.0),
}

JOINT_RANGES_DEG: dict[str, tuple[float, float]] = {
    # robots.md, in the model's joint (and actuator) order; the DIP hyperextension (-10) is a proxy for "small
    # hyperextension allowed", the MCP one (-30) is robots.md's "hyperextension to about -30".
    "thumb_cmc_flex": (-25.0, 35.0),
    "thumb_cmc_abd": (-30.0, 60.0),
    "thumb_mcp": (-10.0, 80.0),
    "thumb_ip": (-15.0, 80.0),
    **{
        name: limits
        for f in FINGERS
        for name, limits in (
            (f"{f}_mcp_abd", _FINGER_ABDUCTION_DEG[f]),
            (f"{f}_mcp", (-30.0, 90.0)),
            (f"{f}_pip", (0.0, 100.0)),
            (f"{f}_dip", (-10.0, 80.0)),
        )
    },
}

# Proxies, as fractions of HL unless stated.
KNUCKLE_X = {"index": 0.115, "middle": 0.0, "ring": -0.11, "little": -0.215}  # lateral position of each finger
PHALANX_RADIUS = {"proximal": 0.046, "middle": 0.041, "distal": 0.036}  # capsule radii, index to ring
LITTLE_FINGER_SCALE = 0.85  # little finger radii relative to the others
THUMB_RADIUS = {"metacarpal": 0.055, "proximal": 0.05, "distal": 0.045}
PALM_HALF_THICKNESS = 0.065  # the palm box's palmar face is at z = +this
PALM_END = 0.40  # the palm box runs from the wrist line (y = 0) to y = this; metacarpal heads fill the rest
METACARPAL_HEAD_START = 0.5  # finger metacarpal capsules run from this fraction of the metacarpal to the MCP
THUMB_ANGLE_DEG = 65.0  # thumb direction at q = 0: radial of +y, measured in the palm plane
THUMB_ELEVATION_DEG = 45.0  # thumb ray at q = 0 lifted this far out of the palm plane (palmar): it rests in front
THUMB_PRONATION_DEG = -90.0  # rotation of the thumb's MCP/IP flexion frame about its long axis: pad faces the fingers
DENSITY = 1100.0  # [kg/m^3] soft tissue and bone
KP = 5.0  # position gain [N m/rad]: 1 N m at 0.2 rad, gravity sag of a finger about 0.005 rad
TORQUE_LIMIT = 1.0  # [N m]
ARMATURE = 2e-4  # [kg m^2]
DAMPING = 0.01  # [N m s/rad]

_FINGER_PHALANGES = ("proximal", "middle", "distal")
_THUMB_BONES = ("metacarpal", "proximal", "distal")


def _num(x: float) -> str:
    """A number for MJCF: 12 significant digits (far below any tolerance here), no "-0"."""
    return f"{float(x) + 0.0:.12g}"


def _vec(*xs: float) -> str:
    return " ".join(_num(x) for x in xs)


def _check_hand_length(hand_length: float) -> float:
    value = check_positive("hand_length", hand_length)
    low, high = HAND_LENGTH_RANGE
    if not low <= value <= high:
        raise InvalidParameterError(
            f"The 'hand_length' parameter must be a length in [{low}, {high}] m. Got {hand_length!r} instead."
        )
    return value


@dataclass(frozen=True)
class _Segment:
    """One body of a digit chain, in its parent's frame; lengths [m], axes unit vectors, angles [rad]."""

    name: str  # body, geom and pad site name
    pos: tuple[float, float, float]  # origin (the joint centre) in the parent body frame
    turn: tuple[float, float, float, float] | None  # fixed orientation (quaternion w, x, y, z) or None
    joints: tuple[tuple[str, tuple[float, float, float]], ...]  # (name, axis), parent side first
    length: float  # along +y to the next joint (the tip for the last segment)
    radius: float
    pad_normal: tuple[float, float, float] = (0.0, 0.0, 1.0)  # palmar side of this segment


_FLEX_AXIS = (1.0, 0.0, 0.0)  # positive flexion turns +y (distal) toward +z (palmar)


def _chain(segments: list[_Segment], tip: str, indent: str) -> list[str]:
    """Nested MJCF bodies of a digit: a capsule along +y per segment, a pad per segment, the tip site at the end.

    The last capsule stops one radius short of the tip, so its cap's apex is the tip site (+z along the digit).
    """
    lines: list[str] = []
    for level, seg in enumerate(segments):
        pad = indent + "  " * (level + 1)
        turn = f' quat="{_vec(*seg.turn)}"' if seg.turn else ""
        lines.append(f'{pad}<body name="{seg.name}" pos="{_vec(*seg.pos)}"{turn}>')
        for joint, axis in seg.joints:
            low, high = np.deg2rad(JOINT_RANGES_DEG[joint])
            lines.append(f'{pad}  <joint name="{joint}" axis="{_vec(*axis)}" range="{_vec(low, high)}"/>')
        last = level == len(segments) - 1
        end = seg.length - seg.radius if last else seg.length
        lines.append(f'{pad}  <geom name="{seg.name}" fromto="0 0 0 0 {_num(end)} 0" size="{_num(seg.radius)}"/>')
        on_surface = np.array([0.0, seg.length / 2, 0.0]) + seg.radius * np.array(seg.pad_normal)
        orientation = "" if seg.pad_normal == (0.0, 0.0, 1.0) else f' zaxis="{_vec(*seg.pad_normal)}"'
        lines.append(f'{pad}  <site name="{seg.name}_pad" pos="{_vec(*on_surface)}"{orientation}/>')
        if last:
            lines.append(f'{pad}  <site name="{tip}" pos="0 {_num(seg.length)} 0" zaxis="0 1 0"/>')
    lines += [indent + "  " * (level + 1) + "</body>" for level in reversed(range(len(segments)))]
    return lines


def _finger(name: str, hl: float) -> list[_Segment]:
    """Segments of one finger from its MCP (x_k, metacarpal, 0) in the hand frame, straight along +y at q = 0."""
    scale = LITTLE_FINGER_SCALE if name == "little" else 1.0
    lengths = np.array(SEGMENT_RATIOS[name][1:]) * hl
    mcp = (KNUCKLE_X[name] * hl, SEGMENT_RATIOS[name][0] * hl, 0.0)
    positions = [mcp, (0.0, lengths[0], 0.0), (0.0, lengths[1], 0.0)]
    joints = [
        ((f"{name}_mcp_abd", (0.0, 0.0, -1.0)), (f"{name}_mcp", _FLEX_AXIS)),
        ((f"{name}_pip", _FLEX_AXIS),),
        ((f"{name}_dip", _FLEX_AXIS),),
    ]
    return [
        _Segment(f"{name}_{bone}", pos, None, j, length, PHALANX_RADIUS[bone] * scale * hl)
        for bone, pos, j, length in zip(_FINGER_PHALANGES, positions, joints, lengths)
    ]


def _thumb_ray(angle: float, elevation: float) -> np.ndarray:
    """(3,) unit direction of the thumb at q = 0 in the hand frame: ``angle`` radial of +y, ``elevation`` palmar."""
    return np.array([np.sin(angle) * np.cos(elevation), np.cos(angle) * np.cos(elevation), np.sin(elevation)])


def _thumb(hl: float) -> list[_Segment]:
    """Segments of the thumb: a ray from the wrist centre, THUMB_ANGLE_DEG radial of +y and THUMB_ELEVATION_DEG
    palmar, pronated after the CMC.

    The metacarpal frame turns about -z by the thumb angle, then about its +x by the elevation (its +y along the ray,
    its +z the ray's palmar normal); the proximal frame turns about the thumb's long axis (+y) by the pronation, so
    its +z (the thumb pad) faces the fingers.
    """
    angle, elevation = np.deg2rad(THUMB_ANGLE_DEG), np.deg2rad(THUMB_ELEVATION_DEG)
    pronation = np.deg2rad(THUMB_PRONATION_DEG)
    lengths = np.array(SEGMENT_RATIOS["thumb"][1:]) * hl
    cmc = tuple(SEGMENT_RATIOS["thumb"][0] * hl * _thumb_ray(angle, elevation))
    metacarpal_turn = quat_multiply(axis_angle_quat((0.0, 0.0, -1.0), angle), axis_angle_quat((1.0, 0.0, 0.0), elevation))
    pronated_pad = (float(np.sin(pronation)), 0.0, float(np.cos(pronation)))  # in the metacarpal frame
    radius = {bone: THUMB_RADIUS[bone] * hl for bone in _THUMB_BONES}
    return [
        _Segment(
            "thumb_metacarpal", cmc, tuple(float(c) for c in metacarpal_turn),
            (("thumb_cmc_flex", (0.0, 0.0, 1.0)), ("thumb_cmc_abd", _FLEX_AXIS)),
            lengths[0], radius["metacarpal"], pronated_pad,
        ),
        _Segment(
            "thumb_proximal", (0.0, lengths[0], 0.0), tuple(float(c) for c in axis_angle_quat((0.0, 1.0, 0.0), pronation)),
            (("thumb_mcp", _FLEX_AXIS),), lengths[1], radius["proximal"],
        ),
        _Segment(
            "thumb_distal", (0.0, lengths[1], 0.0), None, (("thumb_ip", _FLEX_AXIS),), lengths[2], radius["distal"]
        ),
    ]


def _palm(hl: float, indent: str) -> list[str]:
    """Palm box, finger metacarpal heads, the palm site and palm pads (geoms and sites of the root body)."""
    x_min = (KNUCKLE_X["little"] - PHALANX_RADIUS["proximal"] * LITTLE_FINGER_SCALE) * hl
    x_max = (KNUCKLE_X["index"] + PHALANX_RADIUS["proximal"]) * hl
    half = np.array([(x_max - x_min) / 2, PALM_END * hl / 2, PALM_HALF_THICKNESS * hl])
    centre = np.array([(x_max + x_min) / 2, PALM_END * hl / 2, 0.0])
    pad = indent + "  "
    lines = [
        f'{pad}<geom name="palm" type="box" pos="{_vec(*centre)}" size="{_vec(*half)}"/>',
    ]
    for name in FINGERS:
        scale = LITTLE_FINGER_SCALE if name == "little" else 1.0
        x, length = KNUCKLE_X[name] * hl, SEGMENT_RATIOS[name][0] * hl
        start = (x, METACARPAL_HEAD_START * length, 0.0)
        lines.append(
            f'{pad}<geom name="{name}_metacarpal" fromto="{_vec(*start)} {_vec(x, length, 0.0)}" '
            f'size="{_num(PHALANX_RADIUS["proximal"] * scale * hl)}"/>'
        )
    lines.append(f'{pad}<site name="palm" pos="{_vec(centre[0], centre[1], half[2])}"/>')
    grid = [(fx, fy) for fy in (-0.5, 0.5) for fx in (-0.6, 0.0, 0.6)]
    for k, (fx, fy) in enumerate(grid):
        on_face = (centre[0] + fx * half[0], centre[1] + fy * half[1], half[2])
        lines.append(f'{pad}<site name="palm_pad_{k}" pos="{_vec(*on_face)}"/>')
    return lines


def human_hand_xml(hand_length: float = DEFAULT_HAND_LENGTH) -> str:
    """MJCF text of the right human hand scaled to ``hand_length``.

    Parameters
    ----------
    hand_length : float
        Hand length HL [m], wrist crease to middle fingertip, in HAND_LENGTH_RANGE. Every length and radius is a
        fixed fraction of HL, so every site position at q = 0 scales linearly with it; angles do not change.

    Returns
    -------
    str
        A complete MJCF model: root body ``hand`` (hand frame: +x radial, +y distal, +z palmar), 20 hinge joints,
        20 position actuators, the sites of the model contract.

    Raises
    ------
    InvalidParameterError
        If ``hand_length`` is not a number in HAND_LENGTH_RANGE.
    """
    hl = _check_hand_length(hand_length)
    indent = "    "
    body = [f'{indent}<body name="hand" childclass="human_hand">', *_palm(hl, indent)]
    body += _chain(_thumb(hl), "thumb_tip", indent)
    for name in FINGERS:
        body += _chain(_finger(name, hl), f"{name}_tip", indent)
    body.append(f"{indent}</body>")
    actuators = [f'    <position class="human_hand" name="{j}" joint="{j}"/>' for j in JOINT_RANGES_DEG]
    header = f"""<mujoco model="human_hand">
  <!--
  GENERATED by synergrasp.robots.human_hand.human_hand_xml(hand_length={_num(hl)}); do not edit by hand.
  A right human hand, 20 DoF, scaled by the hand length HL = {_num(hl)} m. Numbers: ../shared/robots.md
  ("Human hand": segment ratios of HL, joint ranges in degrees); the proxies (knuckle spacing, radii, palm box,
  density {_num(DENSITY)} kg/m^3, thumb direction and pronation, gains, armature, damping, torque limit) and the
  frames are documented in synergrasp/robots/human_hand.py.
  Hand frame: +x radial (thumb side), +y distal, +z palmar. Palm site: +z out of the palm.
  Collision: contype="0" conaffinity="1" (collides with objects, never with itself).
  -->
  <compiler angle="radian" autolimits="true"/>
  <option integrator="implicitfast"/>

  <default>
    <default class="human_hand">
      <joint type="hinge" armature="{_num(ARMATURE)}" damping="{_num(DAMPING)}"/>
      <geom type="capsule" contype="0" conaffinity="1" condim="4" density="{_num(DENSITY)}" rgba="0.87 0.72 0.6 1"/>
      <site type="sphere" size="{_num(0.005 * hl)}" rgba="1 0.3 0.1 1" group="4"/>
      <position kp="{_num(KP)}" dampratio="1" inheritrange="1" forcelimited="true"
                forcerange="{_vec(-TORQUE_LIMIT, TORQUE_LIMIT)}"/>
    </default>
  </default>

  <worldbody>
"""
    footer = "  </worldbody>\n\n  <actuator>\n" + "\n".join(actuators) + "\n  </actuator>\n</mujoco>\n"
    return header + "\n".join(body) + "\n" + footer


def default_model_path() -> Path:
    """Path of the shipped ``models/human_hand.xml``."""
    return Path(__file__).parent / "models" / "human_hand.xml"


def write_default_model() -> Path:
    """Write ``human_hand_xml()`` (default HL) to the shipped model file; return its path."""
    path = default_model_path()
    path.write_text(human_hand_xml())
    return path
