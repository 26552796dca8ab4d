"""The command line: output contracts, and bad input giving one line on stderr, exit code 2 and no output file."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

from synergrasp.cli import main
from synergrasp.objects import Mesh, get_object
from synergrasp.robots import builtin_robot_names, load_robot

from model_checks import USER_HAND


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_robots_json_lists_every_builtin_with_counts_from_its_model(capsys):
    code, out, _ = run(capsys, "robots", "--json")
    assert code == 0
    listed = {r["name"]: r for r in json.loads(out)}
    assert set(listed) == set(builtin_robot_names()) >= {"barrett", "schunk_svh", "kuka_lwr4", "kuka_lwr4_svh", "human_hand"}
    expected = {"barrett": (8, 4), "schunk_svh": (20, 9), "kuka_lwr4": (7, 7), "kuka_lwr4_svh": (27, 16)}
    for name, (joints, actuators) in expected.items():
        assert (listed[name]["joints"], listed[name]["actuators"]) == (joints, actuators)
        assert listed[name]["mjcf"] == str(load_robot(name).mjcf_path)
    assert listed["barrett"]["kind"] == "hand" and listed["kuka_lwr4"]["kind"] == "arm"


def test_objects_export_round_trip(tmp_path, capsys):
    out_file = tmp_path / "flask.obj"
    code, out, _ = run(capsys, "objects", "--export", "spray_flask", "--out", str(out_file))
    assert code == 0 and out.strip() == str(out_file)
    flask = get_object("spray_flask")
    mesh = Mesh.from_file(out_file)
    points = flask.sample_surface(200, seed=1).points
    # The exported surface is the flask's surface, up to tessellation.
    assert np.abs(mesh.signed_distance(points)).max() < 2e-3
    np.testing.assert_allclose(mesh.aabb.extents, flask.aabb.extents, atol=2e-3)


def test_objects_json_names_the_builtins_and_families(capsys):
    code, out, _ = run(capsys, "objects", "--json")
    data = json.loads(out)
    assert code == 0
    assert {o["name"] for o in data["objects"]} >= {"spray_flask", "sphere", "cylinder", "box"}
    flask = next(o for o in data["objects"] if o["name"] == "spray_flask")
    assert 0.24 <= max(flask["size_m"]) <= 0.26
    assert {f["family"] for f in data["families"]} == {"sphere", "cylinder", "box"}


@pytest.mark.parametrize(
    "argv, message",
    [
        (["render", "--hand", "no_such_hand"], "unknown robot 'no_such_hand'"),
        (["render", "--hand", "barrett", "--object", "teapot"], "unknown object 'teapot'"),
        (["render", "--hand", "barrett", "--object", "sphere:radius=0.1"], "radius"),
        (["render", "--hand", "barrett", "--joints", "0.1", "0.2"], "'--joints' parameter"),
        (["objects", "--export", "sphere:diameter=-1"], "'--export' and '--out'"),
    ],
)
def test_bad_input_gives_one_line_and_exit_2_and_no_file(tmp_path, capsys, argv, message):
    out_file = tmp_path / "out.png"
    code, _, err = run(capsys, *argv, "--out", str(out_file)) if argv[0] == "render" else run(capsys, *argv)
    assert code == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1
    assert not out_file.exists()
    assert list(tmp_path.iterdir()) == []


def test_broken_mesh_and_broken_mjcf_are_one_line_errors(tmp_path, capsys):
    garbage = tmp_path / "broken.obj"
    garbage.write_text("this is not a mesh\nv 1 2\nf 9 9 9\n")
    code, _, err = run(capsys, "render", "--hand", "barrett", "--object", str(garbage), "--out", str(tmp_path / "a.png"))
    assert code == 2 and "broken.obj" in err and len(err.strip().splitlines()) == 1
    bad_hand = tmp_path / "hand.xml"
    bad_hand.write_text("<mujoco><worldbody><body><joint type='hinge'/><geom type='box' size='1'/></body></wrong></mujoco>")
    code, _, err = run(capsys, "render", "--hand", str(bad_hand), "--out", str(tmp_path / "b.png"))
    assert code == 2 and "does not compile" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "a.png").exists() and not (tmp_path / "b.png").exists()


def test_bad_input_from_a_real_process_has_no_traceback(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "synergrasp", "render", "--hand", "nope", "--out", str(tmp_path / "x.png")],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2
    assert "Traceback" not in result.stderr and result.stderr.count("\n") == 1


def test_render_shows_the_object_and_the_hand(tmp_path, capsys):
    hand_only = tmp_path / "hand.png"
    with_object = tmp_path / "with_object.png"
    assert run(capsys, "render", "--hand", "barrett", "--out", str(hand_only), "--width", "160", "--height", "120")[0] == 0
    code, _, _ = run(capsys, "render", "--hand", "barrett", "--object", "sphere:diameter=0.09", "--joints", "0.3", "1", "1", "1",
                     "--out", str(with_object), "--width", "160", "--height", "120")
    assert code == 0
    a = matplotlib.image.imread(hand_only)[..., :3]
    b = matplotlib.image.imread(with_object)[..., :3]
    assert a.shape == b.shape == (120, 160, 3)
    # The object is orange (red well above blue); the bare hand is grey on a grey-blue background.
    orange = lambda img: np.mean((img[..., 0] - img[..., 2]) > 0.3)  # noqa: E731
    assert orange(a) < 0.001 < orange(b)
    assert np.std(a) > 0.02  # not a blank frame


def test_help_of_every_command_loads_no_mujoco_sklearn_or_h5py():
    """``synergrasp --help`` and every (sub)command's ``--help``, each in a fresh interpreter: the heavy libraries
    are imported only when a command runs."""
    script = """
import contextlib, io, json, sys
from synergrasp.cli.main import build_parser, main
parser = build_parser()
commands = [[]]
for action in parser._subparsers._group_actions:
    for name, sub in action.choices.items():
        commands.append([name])
        for inner in sub._subparsers._group_actions if sub._subparsers else ():
            commands += [[name, child] for child in inner.choices]
loaded = {}
for command in commands:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):
        main([*command, "--help"])
    loaded[" ".join(command)] = [m for m in ("mujoco", "sklearn", "h5py") if m in sys.modules]
print(json.dumps(loaded))
"""
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    loaded = json.loads(result.stdout)
    assert "mnn train" in loaded and "demo" in loaded and len(loaded) > 15
    assert {command: modules for command, modules in loaded.items() if modules} == {}


def test_command_defaults_are_the_library_defaults():
    """The defaults typed in the parsers (which load no MuJoCo) are those of the functions they call."""
    import inspect

    from synergrasp.cli.main import build_parser
    from synergrasp.demonstration.synthetic import synthesize_demonstrations
    from synergrasp.ensemble.grasp_networks import train_grasp_networks
    from synergrasp.generate import generate_grasps

    parser = build_parser()
    generate = parser.parse_args(["generate", "--out", "g.h5"])
    defaults = inspect.signature(generate_grasps).parameters
    assert (generate.positions, generate.orientations) == (defaults["positions"].default,
                                                          defaults["orientations"].default)
    demonstrate = parser.parse_args(["demonstrate", "--out", "d"])
    assert demonstrate.subjects == inspect.signature(synthesize_demonstrations).parameters["n_subjects"].default
    train = parser.parse_args(["mnn", "train", "robot_grasps.h5", "--out", "mnn.h5"])
    assert train.nets == inspect.signature(train_grasp_networks).parameters["n_networks"].default
    from synergrasp.pipeline.dataset import DatasetSettings

    dataset, library = parser.parse_args(["dataset", "sphere:diameter=0.05", "--out", "d"]), DatasetSettings("h")
    assert (tuple(dataset.stages.split(",")), dataset.trials, dataset.positions, dataset.seed, dataset.restarts) == (
        library.stages, library.trials, library.positions, library.seed, library.restarts)
    learning = library.learning
    assert (dataset.synergies, dataset.learn_rows, dataset.synthesis_trials) == (
        learning.synergies, learning.rows, learning.synthesis_trials)
    from synergrasp.pipeline.dataset import LEARN_ROWS

    dataset_parser = parser._subparsers._group_actions[0].choices["dataset"]
    learn_rows = next(a for a in dataset_parser._actions if a.dest == "learn_rows")
    assert tuple(learn_rows.choices) == LEARN_ROWS


def test_robots_describes_one_hand_as_the_tool_sees_it(tmp_path, capsys):
    from synergrasp.robots import site_poses
    from synergrasp.robots.hand_closing import open_hand

    code, out, _ = run(capsys, "robots", "--hand", "barrett", "--json")
    assert code == 0
    barrett = json.loads(out)
    assert {a["name"]: (a["closing"], a["posture"]) for a in barrett["actuators"]} == {
        "spread": (0, True), "f1": (1, False), "f2": (1, False), "f3": (1, False)}
    assert {c["joint"]: (c["follows"], round(c["gain"], 6)) for c in barrett["couplings"]} == {
        "f1_dist": ("f1_prox", 0.333333), "f2_dist": ("f2_prox", 0.333333), "f3_dist": ("f3_prox", 0.333333),
        "f2_spread": ("f1_spread", 1.0)}
    hand = load_robot("barrett")
    palm = site_poses(hand, hand.joints_from_actuated(open_hand(hand)), ["palm"])
    np.testing.assert_allclose(barrett["palm"]["position_m"], palm.position[0], atol=1e-12)
    np.testing.assert_allclose(barrett["palm"]["approach_axis"], palm.rotation[0] @ hand.approach_axis, atol=1e-12)
    assert barrett["backdrivable"] is False and len(barrett["clutch_couplings"]) == 3
    # a user's MJCF path, its palm frame named by a sidecar site
    path = tmp_path / "gripper.xml"
    path.write_text(USER_HAND)
    (tmp_path / "gripper.toml").write_text('palm_site = "frame"\n[sites.frame]\nbody = "palm_body"\npos = [0, 0, 0.02]\n')
    code, out, _ = run(capsys, "robots", "--hand", str(path))
    assert code == 0 and "palm: site frame at (0.0000, 0.0000, 0.0200) m, approach axis (0.000, 0.000, 1.000)" in out
    assert "left_j" in out and "right_j" in out  # the joint table; right_j follows left_j
    code, _, err = run(capsys, "robots", "--hand", "nowhere")
    assert code == 2 and err.count("\n") == 1 and "unknown robot 'nowhere'" in err


SHADOW = Path(__file__).resolve().parents[2] / "shared" / "ecosystem" / "hands" / "shadow_hand" / "right_hand.xml"


@pytest.mark.skipif(not SHADOW.is_file(), reason="the shared ecosystem hands are not on this machine")
def test_robots_shows_what_the_tool_makes_of_the_shadow_hand_as_shipped(capsys):
    """The Shadow hand's MJCF starts at the forearm, has one site and drives J1 + J2 of four fingers by tendons:
    the palm is the root, the wrist the mount; each tendon is one coordinate whose servo target is twice it; the
    palm frame faces the side of the MJCF's own grasp_site (-y of the palm) and has a fingertip on each distal."""
    code, out, _ = run(capsys, "robots", "--hand", str(SHADOW), "--json")
    assert code == 0
    shadow = json.loads(out)
    assert shadow["root_body"] == "rh_palm" and shadow["mount_joints"] == ["rh_WRJ2", "rh_WRJ1"]
    assert {"root_body", "palm_site", "approach_axis", "fingertip_sites"} <= set(shadow["inferred"])
    tendons = {a["name"]: (a["coordinate"], a["length_gain"]) for a in shadow["actuators"] if a["length_gain"] != 1}
    assert tendons == {f"rh_A_{f}J0": (f"rh_{f}J2", 2.0) for f in ("FF", "MF", "RF", "LF")}
    assert {c["joint"]: c["follows"] for c in shadow["couplings"]} == {f"rh_{f}J1": f"rh_{f}J2"
                                                                       for f in ("FF", "MF", "RF", "LF")}
    assert not any(a["name"].startswith("rh_A_WRJ") for a in shadow["actuators"])
    assert shadow["palm"]["approach_axis"][1] < -0.95  # the palm faces -y
    assert sorted(shadow["fingertip_sites"]) == sorted(f"synergrasp_tip_rh_{f}distal" for f in ("ff", "mf", "rf", "lf", "th"))
