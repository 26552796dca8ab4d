"""Demonstration folders: ours, and a real session's manifest pairing hand and arm recordings with time windows;
pairs whose palms disagree are named, not mapped."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from _mvn_export import write_mvn_export

from synergrasp.cli import main
from synergrasp.demonstration.folder import HAND_FILE, MANIFEST_FILE, PALM_AGREEMENT, read_demonstrations
from synergrasp.demonstration.mvnx import MvnxRecording, read_mvnx
from synergrasp.demonstration.synthetic import synthesize_demonstrations
from synergrasp.errors import FileFormatError
from synergrasp.io.demonstration import read_hand_recording


@pytest.fixture(scope="module")
def ours(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ours")
    synthesize_demonstrations(folder, n_subjects=1, seed=1, n_demonstrations=4)
    return folder


def _padded(recording: MvnxRecording, before: int, after: int) -> MvnxRecording:
    """The recording with its first frame held ``before`` frames earlier and its last ``after`` frames longer (the
    person standing still before and after the reach), times shifted to start at 0."""
    rows = np.concatenate([np.zeros(before, int), np.arange(recording.frames), np.full(after, recording.frames - 1)])
    count = len(rows)
    return MvnxRecording(segments=recording.segments, frame_rate=recording.frame_rate,
                         time=np.arange(count) * 1000.0 / recording.frame_rate, index=np.arange(count),
                         orientation=recording.orientation[rows], position=recording.position[rows],
                         subject=recording.subject)


def _session(ours, folder, pairs):
    """A real session's layout: one hand file elsewhere, MVN exports with idle frames, a manifest of ``pairs``
    ((hand row, arm demonstration), ...) with the windows of the reaches."""
    hand = read_hand_recording(ours / HAND_FILE)
    (folder / "hand").mkdir(parents=True)
    (folder / "arm").mkdir()
    shutil.copy(ours / HAND_FILE, folder / "hand" / "session.h5")
    lines = []
    for row, arm in pairs:
        original = read_mvnx(ours / hand.arm_recording[arm])
        write_mvn_export(folder / "arm" / f"take{arm}.mvnx", _padded(original, 30, 45))
        start = 30 / original.frame_rate
        end = start + (original.frames - 1) / original.frame_rate
        lines += ["[[demonstration]]", f'object = "{hand.object_spec[row]}"', f'grasp = "{hand.grasp_type[row]}"',
                  'hand = "hand/session.h5"', f"hand_row = {row}", f'arm = "arm/take{arm}.mvnx"',
                  f"window = [{start!r}, {end!r}]", ""]
    (folder / MANIFEST_FILE).write_text("\n".join(lines))
    return hand


def test_our_folders_palms_agree(ours):
    demonstrations = read_demonstrations(ours)
    assert len(demonstrations.arms) == 4
    assert np.all(demonstrations.palm_disagreement < PALM_AGREEMENT / 5)


def test_a_manifest_pairs_recordings_and_its_windows_cut_the_reaches(ours, tmp_path):
    hand = _session(ours, tmp_path / "session", [(2, 2), (0, 0), (3, 3)])
    session, reference = read_demonstrations(tmp_path / "session"), read_demonstrations(ours)
    assert session.hand.object_spec == tuple(hand.object_spec[k] for k in (2, 0, 3))
    np.testing.assert_array_equal(session.hand.fingertips, hand.fingertips[[2, 0, 3]])
    for arm, k in zip(session.arms, (2, 0, 3)):  # the window holds the reach and nothing else
        original = reference.arms[k]
        assert arm.frames == original.frames and arm.segments[10] == "RightHand"
        np.testing.assert_array_equal(arm.position[:, arm.segment("RightHand")],
                                      original.position[:, original.segment("RightHand")])
    np.testing.assert_allclose(session.palm_disagreement, reference.palm_disagreement[[2, 0, 3]], atol=1e-12)


def test_pairs_of_different_grasps_are_named_and_map_refuses_them(ours, tmp_path, capsys):
    _session(ours, tmp_path / "session", [(0, 0), (1, 3), (2, 2)])  # hand row 1 paired with the arm of grasp 3
    disagreement = read_demonstrations(ours).palm_disagreement
    with pytest.raises(FileFormatError, match=r"1 of 3 demonstrations .* 2 \(arm/take3.mvnx: [0-9.]+ m\)"):
        read_demonstrations(tmp_path / "session")
    assert disagreement.max() < PALM_AGREEMENT
    assert main(["map", str(tmp_path / "session"), "--out", str(tmp_path / "g.h5")]) == 2
    error = capsys.readouterr().err
    assert "not the same grasp" in error and error.count("\n") == 1 and not (tmp_path / "g.h5").exists()


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace('grasp = "', 'grip = "', 1), "has no grasp"),
    (lambda t: t.replace("hand_row = 0", "hand_row = 99", 1), "hand_row 99 is not a row"),
    (lambda t: t.replace("window = [", "window = [9.0, 1.0, ", 1), "window must be"),
    (lambda t: t.replace('object = "', 'object = "other_', 1), "the manifest says"),
    (lambda t: t + "\n[[demonstration", "not a valid TOML manifest"),
])
def test_a_bad_manifest_gives_one_line_naming_the_demonstration(ours, tmp_path, edit, message):
    _session(ours, tmp_path / "session", [(0, 0)])
    manifest = tmp_path / "session" / MANIFEST_FILE
    manifest.write_text(edit(manifest.read_text()))
    with pytest.raises(FileFormatError, match=message) as info:
        read_demonstrations(tmp_path / "session")
    assert "\n" not in str(info.value)
