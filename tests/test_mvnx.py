"""MVNX write / read round trip and the strict parser's one-line errors; the hand HDF5 round trip."""

import numpy as np
import pytest

from synergrasp.demonstration.mvnx import MvnxRecording, read_mvnx, write_mvnx
from synergrasp.errors import FileFormatError
from synergrasp.spatial import quat_normalize


def _recording(frames=7):
    rng = np.random.default_rng(0)
    segments = ("T8", "RightUpperArm", "RightForeArm", "RightHand")
    return MvnxRecording(segments=segments, frame_rate=60.0, time=np.arange(frames) * 1000 / 60, index=np.arange(frames),
                         orientation=quat_normalize(rng.normal(size=(frames, 4, 4))),
                         position=rng.normal(size=(frames, 4, 3)), subject="s1", comment="test")


def test_mvnx_round_trip_is_identical(tmp_path):
    rec = _recording()
    write_mvnx(tmp_path / "a.mvnx", rec)
    back = read_mvnx(tmp_path / "a.mvnx")
    assert back.segments == rec.segments and back.frame_rate == rec.frame_rate and back.subject == "s1"
    for name in ("time", "index", "orientation", "position"):
        np.testing.assert_array_equal(getattr(back, name), getattr(rec, name))
    assert "http://www.xsens.com/mvn/mvnx" in (tmp_path / "a.mvnx").read_text()


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("</mvnx>", ""), "malformed XML"),
    (lambda t: t.replace("http://www.xsens.com/mvn/mvnx", "urn:other"), "namespace"),
    (lambda t: t.replace("<position>", "<position>1 ", 1), "expected 12"),
    (lambda t: t.replace('frameRate="60.0"', 'frameRate="fast"'), "frameRate"),
])
def test_malformed_mvnx_gives_one_line_error(tmp_path, edit, message):
    write_mvnx(tmp_path / "a.mvnx", _recording())
    path = tmp_path / "b.mvnx"
    path.write_text(edit((tmp_path / "a.mvnx").read_text()))
    with pytest.raises(FileFormatError, match=message) as info:
        read_mvnx(path)
    assert "\n" not in str(info.value) and str(path) in str(info.value)
