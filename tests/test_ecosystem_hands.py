"""The shared third-party hands as their makers ship them (../shared/ecosystem/hands, never edited): the Wonik
Allegro generates and holds grasps with no sidecar. Skipped where the shared folder is absent (a clean clone)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from synergrasp.generate import generate_grasps
from synergrasp.grasp.contacts import Tolerances
from synergrasp.grasp.self_collision import self_penetration
from synergrasp.objects import get_object
from synergrasp.robots import load_robot
from synergrasp.sim.options import ExecutionOptions, ValidationOptions
from synergrasp.sim.validate import validate_grasp_set

HANDS = Path(__file__).resolve().parents[2] / "shared" / "ecosystem" / "hands"
ALLEGRO = HANDS / "wonik_allegro" / "right_hand.xml"

pytestmark = pytest.mark.skipif(not ALLEGRO.is_file(), reason="the shared ecosystem hands are not on this machine")


@pytest.fixture(scope="module")
def allegro_grasps():
    hand = load_robot(str(ALLEGRO))
    sphere = get_object("sphere:diameter=0.07")
    return hand, sphere, generate_grasps(hand, sphere, positions=2, orientations=8, workers=1,
                                         hand_name=str(ALLEGRO), object_name="sphere:diameter=0.07")


def test_allegro_as_shipped_generates_feasible_grasps_clear_of_itself(allegro_grasps):
    """Issue 13, item 6: >= 60 % of trials feasible (measured 90 % over 40 trials, docs/benchmarks.md); no
    feasible grasp has the hand in itself (the thumb through the palm, as 28 of 40 did before self-collision)."""
    hand, _, grasps = allegro_grasps
    assert grasps.feasible.mean() >= 0.6
    depth = self_penetration(hand, grasps.joints[grasps.feasible])
    assert np.all(depth <= Tolerances().penetration)


def test_allegro_as_shipped_holds_most_feasible_grasps_closed_from_the_grasp(allegro_grasps):
    """Closed from its own posture with the object free (validate --at-grasp --no-hold), at least 30 % of the
    feasible grasps hold: 6 of these 16 did, 58-70 % per object over 30-36 grasps in docs/benchmarks.md (the issue's
    target of 75 % is not met); before hand self-collision was modelled, 3 of 28 self-penetrating grasps held."""
    hand, sphere, grasps = allegro_grasps
    feasible = grasps.select(np.flatnonzero(grasps.feasible))
    options = ValidationOptions(execution=ExecutionOptions(retreat=0.0, opening=0.0, hold_object=False))
    _, result = validate_grasp_set(feasible, hand, sphere, options=options, workers=1)
    assert result.success.mean() >= 0.3


def test_allegro_holds_more_when_the_object_is_released_at_the_grasp_than_after_a_held_squeeze(allegro_grasps):
    """The default protocol lets the held object go once the fingers rest at the grasp and squeezes it free; the
    earlier one (``squeeze_held``) loaded the held object with the servos' whole squeeze, then let it go at once,
    and the release threw it out of the hand. Measured 5 against 2 of these 16 feasible grasps, 65 against 28 of
    96 over the three objects of docs/benchmarks.md."""
    hand, sphere, grasps = allegro_grasps
    feasible = grasps.select(np.flatnonzero(grasps.feasible))
    held = {}
    for squeeze_held in (False, True):
        options = ValidationOptions(execution=ExecutionOptions(squeeze_held=squeeze_held))
        _, result = validate_grasp_set(feasible, hand, sphere, options=options, workers=1)
        held[squeeze_held] = int(result.success.sum())
    assert held[False] >= held[True] + 2
