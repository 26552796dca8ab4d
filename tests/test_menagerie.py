"""Hand specs ``menagerie:NAME[/ENTRY]`` (synergrasp.robots.menagerie): the file the mujoco-menagerie package gives is
loaded as a user's MJCF path under the spec string, and each way it fails is one line and exit code 2.

Never the network, never an installed mujoco-menagerie: a fake module of the package's API (``get``, ``names``,
``Robot.entry_points``/``entry_names``/``default_model``/``xml``, the error classes, as read from the package
2026.10.4) stands in ``sys.modules``; its model folders are the copies in ../shared/ecosystem/hands/ or a small MJCF
written here.
"""

from __future__ import annotations

import json
import sys
import types
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from synergrasp.cli import main
from synergrasp.robots import load_robot

from model_checks import USER_HAND

HANDS = Path(__file__).resolve().parents[2] / "shared" / "ecosystem" / "hands"
ALLEGRO = HANDS / "wonik_allegro" / "right_hand.xml"


class _errors:
    """The package's error classes (mujoco_menagerie._errors)."""

    class MenagerieError(Exception):
        pass

    class UnknownRobotError(MenagerieError, LookupError):
        pass

    class DownloadError(MenagerieError):
        pass


@dataclass(frozen=True)
class _EntryPoint:
    name: str
    kind: str
    file: str


@dataclass(frozen=True)
class _Robot:
    """The package's ``Robot``, as far as synergrasp uses it: ``xml`` is ``path() / entry(entry).file`` there."""

    name: str
    folder: Path
    entry_points: tuple[_EntryPoint, ...]
    default_model: str
    default_scene: str | None
    failure: str | None = None  # raise DownloadError with this message, as the package does offline

    @property
    def entry_names(self) -> tuple[str, ...]:
        return tuple(e.name for e in self.entry_points)

    def xml(self, entry: str | None = None, cache: object = None) -> Path:
        if self.failure is not None:
            raise _errors.DownloadError(self.failure)
        entry = entry or self.default_scene or self.default_model  # the package's default: the scene
        return self.folder / next(e.file for e in self.entry_points if e.name == entry)


def _fake_package(robots: dict[str, _Robot]) -> types.ModuleType:
    module = types.ModuleType("mujoco_menagerie")
    module.MenagerieError = _errors.MenagerieError
    module.UnknownRobotError = _errors.UnknownRobotError
    module.DownloadError = _errors.DownloadError
    module.names = lambda: sorted(robots)

    def get(name: str) -> _Robot:
        if name not in robots:
            raise module.UnknownRobotError(f"Unknown robot {name!r}.")
        return robots[name]

    module.get = get
    return module


def _hand_folder(name: str, folder: Path, **fields) -> _Robot:
    """A model folder laid out as Menagerie's hands are: two hands and their scenes. The default model is the right
    hand here (the package's is left_hand; the shared copies hold the right hand alone)."""
    entries = tuple(_EntryPoint(e, "scene" if e.startswith("scene") else "robot", f"{e}.xml")
                    for e in ("left_hand", "right_hand", "scene_left", "scene_right"))
    return _Robot(name, folder, entries, default_model="right_hand", default_scene="scene_right", **fields)


@pytest.fixture
def menagerie(monkeypatch):
    """Installs a fake mujoco-menagerie with the given model folders: ``menagerie(robots)``."""

    def install(*robots: _Robot) -> None:
        monkeypatch.setitem(sys.modules, "mujoco_menagerie", _fake_package({r.name: r for r in robots}))

    return install


@pytest.fixture
def allegro(menagerie):
    if not ALLEGRO.is_file():
        pytest.skip("the shared ecosystem hands are not on this machine")
    menagerie(_hand_folder("wonik_allegro", ALLEGRO.parent))


def _same_robot(a, b) -> None:
    assert a.joint_names == b.joint_names and a.actuator_names == b.actuator_names
    assert a.actuated_names == b.actuated_names and a.root_body == b.root_body
    np.testing.assert_array_equal(a.joint_lower, b.joint_lower)
    np.testing.assert_array_equal(a.joint_upper, b.joint_upper)
    np.testing.assert_array_equal(a.coupling, b.coupling)
    assert a.mjcf_path == b.mjcf_path


@pytest.mark.parametrize("spec", ["menagerie:wonik_allegro/right_hand", "menagerie:wonik_allegro/right_hand.xml",
                                  "menagerie:wonik_allegro"])
def test_a_menagerie_spec_loads_the_package_file_as_its_path_does_under_the_spec_name(allegro, spec):
    """By entry name, by file name, and without an entry (the default model, not the default scene, which the
    fake folder lacks): the robot of ALLEGRO's path, named by the spec string."""
    hand = load_robot(spec)
    by_path = load_robot(ALLEGRO)
    assert hand.name == spec and by_path.name == str(ALLEGRO)
    assert hand.mjcf_path == ALLEGRO.resolve() and hand.nj == 16 and len(hand.actuator_names) == 16
    _same_robot(hand, by_path)


def test_a_sidecar_beside_the_package_file_is_read_as_beside_a_path(tmp_path, menagerie):
    (tmp_path / "gripper.xml").write_text(USER_HAND)
    (tmp_path / "gripper.synergrasp.toml").write_text('palm_site = "palm_centre"\nfingertip_sites = ["left_tip"]\n')
    menagerie(_Robot("tiny_gripper", tmp_path, (_EntryPoint("gripper", "robot", "gripper.xml"),),
                     default_model="gripper", default_scene=None))
    hand = load_robot("menagerie:tiny_gripper")
    assert hand.name == "menagerie:tiny_gripper"
    assert hand.palm_site == "palm_centre" and hand.fingertip_sites == ("left_tip",)
    _same_robot(hand, load_robot(tmp_path / "gripper.xml"))


def test_robots_describes_a_menagerie_hand_under_its_spec(allegro, capsys):
    code = main(["robots", "--hand", "menagerie:wonik_allegro/right_hand", "--json"])
    out, err = capsys.readouterr()
    assert code == 0 and err == ""
    description = json.loads(out)
    assert description["name"] == "menagerie:wonik_allegro/right_hand"
    assert description["mjcf"] == str(ALLEGRO.resolve()) and len(description["joints"]) == 16


OFFLINE = ("https://example.invalid/wonik_allegro-42564d556620bc0c.tar.xz: "
           "<urlopen error [Errno -3] Temporary failure in name resolution>")


@pytest.mark.parametrize("installed, spec, message", [
    (False, "menagerie:wonik_allegro",
     "error: hand spec 'menagerie:wonik_allegro' needs the mujoco-menagerie package: "
     "pip install 'synergrasp[menagerie]' (or pip install mujoco-menagerie)"),
    (True, "menagerie:allegro",
     "error: unknown MuJoCo Menagerie model 'allegro'; available: shadow_hand, wonik_allegro"),
    (True, "menagerie:wonik_allegro/scene",
     "error: unknown wonik_allegro entry point 'scene'; available: left_hand, right_hand, scene_left, scene_right"),
    (True, "menagerie:shadow_hand/right_hand",
     "error: cannot get MuJoCo Menagerie model 'shadow_hand' (a first use downloads it, which needs the internet): "
     + OFFLINE),
    (True, "menagerie:", "error: hand spec 'menagerie:' is not menagerie:NAME or menagerie:NAME/ENTRY"),
    (True, "menagerie:wonik_allegro/", "error: hand spec 'menagerie:wonik_allegro/' is not menagerie:NAME"),
])
def test_each_menagerie_failure_is_one_line_and_exit_2(tmp_path, monkeypatch, menagerie, capsys, installed, spec,
                                                     message):
    if installed:
        menagerie(_hand_folder("wonik_allegro", tmp_path), _hand_folder("shadow_hand", tmp_path, failure=OFFLINE))
    else:
        monkeypatch.setitem(sys.modules, "mujoco_menagerie", None)  # import mujoco_menagerie raises ImportError
    code = main(["robots", "--hand", spec])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.startswith(f"synergrasp robots: {message}")
    assert err.count("\n") == 1 and "Traceback" not in err
