"""Which way a hand closes: from its geometry, held for its posture actuators, overridden by its sidecar."""

from __future__ import annotations

import numpy as np
import pytest

from synergrasp.errors import ModelError, NotFoundError
from synergrasp.robots import load_robot
from synergrasp.robots.hand_closing import closing_directions, geometric_closing_direction

from model_checks import USER_HAND

# the same gripper with both hinge axes reversed and room to turn both ways: its fingers close at negative angles
REVERSED = USER_HAND.replace('axis="0 1 0" range="0 1"', 'axis="0 -1 0" range="-1 1"').replace(
    'axis="0 -1 0" range="0 1"', 'axis="0 1 0" range="-1 1"').replace("<position ", '<position name="grip" ')


def test_builtin_hands_close_their_fingers_and_hold_their_posture_actuators():
    barrett = load_robot("barrett")
    np.testing.assert_array_equal(closing_directions(barrett), [0, 1, 1, 1])  # f1_spread held
    svh = load_robot("schunk_svh")
    held = {svh.actuator_coordinate(a) for a in svh.posture_actuators}
    assert held == {svh.actuated_names.index("thumb_opposition"), svh.actuated_names.index("little_spread")}
    expected = [0.0 if k in held else 1.0 for k in range(svh.na)]
    np.testing.assert_array_equal(closing_directions(svh), expected)
    assert geometric_closing_direction(svh)[svh.actuated_names.index("thumb_opposition")] == 1.0  # the geometry alone


def test_a_hand_that_closes_at_negative_angles_and_its_sidecar_override(tmp_path):
    path = tmp_path / "reversed.xml"
    path.write_text(REVERSED)
    np.testing.assert_array_equal(closing_directions(load_robot(path)), [-1.0])
    (tmp_path / "reversed.toml").write_text("closing_directions = { grip = 0 }\n")
    np.testing.assert_array_equal(closing_directions(load_robot(path)), [0.0])


@pytest.mark.parametrize(("text", "error", "message"), [
    ("closing_directions = { grip = 2 }\n", ModelError, "closing_directions grip must be 1, -1 or 0"),
    ("closing_directions = { grip = true }\n", ModelError, "closing_directions grip must be 1, -1 or 0"),
    ("closing_directions = { thumb = 1 }\n", NotFoundError, "unknown actuator 'thumb'"),
    ("closing_directions = [1]\n", ModelError, "closing_directions must be a table"),
])
def test_closing_direction_sidecar_errors(tmp_path, text, error, message):
    path = tmp_path / "reversed.xml"
    path.write_text(REVERSED)
    (tmp_path / "reversed.toml").write_text(text)
    with pytest.raises(error, match=message):
        load_robot(path)


def test_the_opposition_of_the_builtin_hands():
    """The Barrett has none to infer (its one held coordinate, the spread, turns two fingers); the SVH's is its
    sidecar's, which also spreads the ring and little finger, so the trials keep cycling it as a spread."""
    from synergrasp.generate.trials import SPREAD_VALUES, make_trials
    from synergrasp.objects import get_object
    from synergrasp.robots.hand_closing import actuated_bounds, opposition

    assert opposition(load_robot("barrett")) is None
    svh = load_robot("schunk_svh")
    opposed = opposition(svh)
    assert opposed is not None and not opposed.inferred and opposed.fingertips > 1
    assert svh.actuated_names[opposed.coordinate] == "thumb_opposition"
    lower, upper = actuated_bounds(svh)
    trials = make_trials(svh, get_object("sphere:diameter=0.07"), positions=1, orientations=8)
    k = opposed.coordinate
    np.testing.assert_allclose(trials.actuated[:, k], np.tile(np.clip(SPREAD_VALUES, lower[k], upper[k]), 2))
