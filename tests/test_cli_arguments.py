"""Bad arguments refused before any work, in one line with exit 2: an output that is one of the command's inputs
(the input left as it was), numbers that are not finite, seeds beyond what a file stores, image sizes."""

from __future__ import annotations

import os

import pytest

from synergrasp.cli import main


def _refused(capsys, arguments: list[str], message: str) -> None:
    assert main(arguments) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and message in error, error


@pytest.mark.parametrize("command", [
    ["learn", "{input}", "--out", "{output}"],
    ["synthesize", "{input}", "--out", "{output}"],
    ["mnn", "train", "{input}", "--out", "{output}"],
    ["mnn", "evaluate", "{input}", "--figure", "{output}"],
    ["validate", "{input}", "--out", "{output}"],
    ["ros", "export", "{input}", "--to", "ros2", "--out", "{output}"],
])
def test_an_output_that_is_an_input_is_refused_and_the_input_is_left_as_it_was(tmp_path, capsys, command):
    source = tmp_path / "input.h5"
    source.write_bytes(b"the user's only copy")
    os.symlink(source, tmp_path / "link.h5")
    for output in (str(source), str(tmp_path / "link.h5"), f"{tmp_path}/./input.h5"):  # however it is spelled
        arguments = [part.format(input=source, output=output) for part in command]
        _refused(capsys, arguments, "is also an input of the command")
    assert source.read_bytes() == b"the user's only copy"


def test_numbers_that_are_not_finite_and_seeds_beyond_64_bits_are_refused(tmp_path, capsys):
    out = tmp_path / "hand.png"
    for option, value in (("--azimuth", "nan"), ("--elevation", "inf"), ("--joints", "-inf")):
        _refused(capsys, ["render", "--hand", "barrett", f"{option}={value}", "--out", str(out)],
                 f"The '{option}' option must be a finite number")
    _refused(capsys, ["generate", "--seed", str(2**70), "--out", str(tmp_path / "g.h5")], "[0, 2^63)")
    _refused(capsys, ["learn", str(out), "--seed", "-1", "--out", str(tmp_path / "m.h5")], "[0, 2^63)")
    _refused(capsys, ["demo", "--paper", "1", "--seeds", "0", "-1", "--out", str(tmp_path / "run")], "[0, 2^63)")
    _refused(capsys, ["demo", "--paper", "2", "--seeds", "3", "--out", str(tmp_path / "run")], "is paper 1's")
    assert not out.exists() and not (tmp_path / "g.h5").exists() and not (tmp_path / "run").exists()


def test_an_image_size_outside_what_is_rendered_is_refused_and_a_large_one_is_drawn(tmp_path, capsys):
    for width in ("0", "-5", "9000"):
        _refused(capsys, ["render", "--hand", "barrett", "--width", width, "--out", str(tmp_path / "x.png")],
                 f"The 'width' parameter must be an integer in [1, 8192]. Got {width}")
    assert not (tmp_path / "x.png").exists()
    from PIL import Image

    assert main(["render", "--hand", "barrett", "--width", "1500", "--height", "40",
                 "--out", str(tmp_path / "wide.png")]) == 0  # wider than the model's offscreen buffer
    assert Image.open(tmp_path / "wide.png").size == (1500, 40)


@pytest.mark.parametrize("command", [["objects", "--export", "{spec}", "--out", "{out}"],
                                     ["generate", "--object", "{spec}", "--out", "{out}"],
                                     ["reach", "{out}", "--object", "{spec}", "--grasp", "power"]])
def test_an_object_larger_than_a_hand_grasps_is_refused_before_any_work(tmp_path, capsys, command):
    out = tmp_path / "out.h5"
    for spec in ("sphere:diameter=1e300", "cylinder:diameter=0.05,height=11", "box:length=0.00001"):
        _refused(capsys, [part.format(spec=spec, out=out) for part in command], "m (an object a hand grasps)")
    assert not out.exists()


def test_an_arm_given_as_the_hand_of_a_generation_is_refused_in_one_line(tmp_path, capsys):
    _refused(capsys, ["generate", "--hand", "kuka_lwr4", "--positions", "1", "--orientations", "1",
                      "--out", str(tmp_path / "g.h5")], "'kuka_lwr4' is not a hand to grasp with: it has no palm site")
    assert not (tmp_path / "g.h5").exists()


def test_counts_whose_arrays_would_not_fit_in_memory_are_refused_before_anything_is_allocated(tmp_path, capsys):
    from synergrasp.ensemble.grasp_networks import train_grasp_networks
    from synergrasp.errors import InvalidParameterError
    from synergrasp.graspable.synthesis_run import synthesize_grasps

    for option in ("--positions", "--orientations"):
        _refused(capsys, ["generate", option, "100000000000", "--out", str(tmp_path / "g.h5")], "GiB; this machine")
    assert not (tmp_path / "g.h5").exists()
    with pytest.raises(InvalidParameterError, match="'n_trials' parameter asks for 1000000000000 items"):
        synthesize_grasps(None, None, None, hand_name="barrett", object_name="sphere", n_trials=10**12)
    with pytest.raises(InvalidParameterError, match="'n_networks' parameter asks for 1000000000 items"):
        train_grasp_networks(None, None, 10**9)


def test_an_output_in_a_folder_that_cannot_take_it_and_zero_workers_are_refused_at_once(tmp_path, capsys):
    for command in (["generate", "--out", str(tmp_path / "no" / "g.h5")],
                    ["map", str(tmp_path), "--out", str(tmp_path / "no" / "rg.h5")]):
        _refused(capsys, command, "is in a folder that does not exist")
    _refused(capsys, ["generate", "--out", "/proc/g.h5"], "cannot be written")
    _refused(capsys, ["demo", "--workers", "0", "--out", str(tmp_path / "demo")], "'--workers' option must be at")
    assert list(tmp_path.iterdir()) == []


def test_unbounded_work_is_refused_before_anything_is_written(tmp_path, capsys):
    _refused(capsys, ["demonstrate", "--subjects", "0", "--out", str(tmp_path / "d")], "'subjects' parameter")
    _refused(capsys, ["demonstrate", "--subjects", "1000000000", "--out", str(tmp_path / "d")], "GiB; this machine")
    (tmp_path / "g.h5").write_bytes(b"")
    _refused(capsys, ["validate", str(tmp_path / "g.h5"), "--test-time", "1e12"], "'test_time' parameter must be at")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.h5"]


def test_a_mesh_scaled_beyond_what_a_hand_grasps_is_refused_before_its_distance_grid(tmp_path, capsys):
    mesh = tmp_path / "tet.obj"
    mesh.write_text("v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0 0 0.05\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
    _refused(capsys, ["generate", "--object", f"{mesh}?scale=10000000", "--out", str(tmp_path / "g.h5")],
             "5e+05 m across; an object a hand grasps is 0.0001 to 10 m")
    assert main(["objects", "--export", f"{mesh}?scale=2", "--out", str(tmp_path / "big.obj")]) == 0
    assert not (tmp_path / "g.h5").exists()


def test_a_second_process_writing_the_same_output_refuses_and_the_lock_goes_with_the_first(tmp_path, capsys):
    import argparse
    import subprocess
    import sys

    from synergrasp.cli.arguments import lock_path, locked_outputs

    out = str(tmp_path / "g.h5")
    with locked_outputs(argparse.Namespace(out=out)):  # this process is the first writer
        assert lock_path(out).exists()
        second = subprocess.run([sys.executable, "-m", "synergrasp", "generate", "--positions", "1",
                                 "--orientations", "1", "--out", out], capture_output=True, text=True, timeout=120)
        assert second.returncode == 2 and second.stderr.count("\n") == 1
        assert "Another process is writing" in second.stderr
    assert not lock_path(out).exists() and not (tmp_path / "g.h5").exists()


@pytest.mark.parametrize("signal_name", ["SIGINT", "SIGTERM"])
def test_ctrl_c_or_sigterm_while_the_command_line_is_built_is_one_line_and_exit_130(monkeypatch, capsys,
                                                                                     signal_name):
    """A signal while the library is imported is noted (a KeyboardInterrupt inside an extension's import would
    come out as an ImportError) and ends the command once the imports are done; the handlers are restored."""
    import importlib
    import signal

    cli_main = importlib.import_module("synergrasp.cli.main")
    build = cli_main.build_parser
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)

    def interrupted():
        os.kill(os.getpid(), getattr(signal, signal_name))
        return build()

    monkeypatch.setattr(cli_main, "build_parser", interrupted)
    assert cli_main.main(["generate", "--out", "g.h5"]) == 130
    assert capsys.readouterr().err == "synergrasp: interrupted\n"
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def _grasp_file(path, rows: int = 6, **names):
    from dataclasses import replace

    from synergrasp.io import write_grasps
    from test_io import make_grasps

    grasps = make_grasps(max(rows, 1), optional=False)
    write_grasps(path, replace(grasps.select(slice(0, rows)), **names))
    return path


@pytest.mark.parametrize("command", [["evaluate", "{file}"], ["validate", "{file}", "--out", "{out}"],
                                     ["learn", "{file}", "--out", "{out}"]])
def test_a_grasp_file_with_no_rows_or_a_hand_or_object_that_is_not_there_is_refused(tmp_path, capsys, command):
    cases = {"empty.h5": ({"rows": 0}, "holds no grasps"),
             "no_hand.h5": ({"hand": "no_such_hand"}, "no_such_hand"),
             "no_object.h5": ({"object": "no_such_object"}, "no_such_object")}
    for name, (change, message) in cases.items():
        path = _grasp_file(tmp_path / name, **change)
        out = tmp_path / "out.h5"
        _refused(capsys, [part.format(file=path, out=out) for part in command], message)
        assert not out.exists()


def test_a_demonstration_naming_no_object_and_robot_grasps_of_the_wrong_shape_are_refused(tmp_path, capsys):
    import h5py

    from synergrasp.demonstration.synthetic import synthesize_demonstrations
    from synergrasp.io._hdf5 import stamp_checksum
    from synergrasp.io.robot_grasps import write_robot_grasps

    from _mnn_data import synthetic_robot_grasps

    hand_file, _ = synthesize_demonstrations(tmp_path / "demo", n_subjects=1, seed=1, n_demonstrations=2)
    with h5py.File(hand_file, "r+") as handle:  # as a faulty writer would have written it: checksum and all
        specs = handle["object_spec"][()]
        specs[0] = b"teapot:spout=2"
        handle["object_spec"][...] = specs
    stamp_checksum(hand_file)
    _refused(capsys, ["inspect", str(hand_file)], "unknown object family 'teapot'")
    _refused(capsys, ["map", str(hand_file.parent), "--out", str(tmp_path / "rg.h5")], "unknown object family 'teapot'")
    grasps = synthetic_robot_grasps()
    columns = {**grasps.columns, "hand_synergies": grasps.columns["hand_synergies"][:, :2]}
    write_robot_grasps(tmp_path / "rg.h5", type(grasps)(columns, grasps.attrs))
    _refused(capsys, ["mnn", "train", str(tmp_path / "rg.h5"), "--out", str(tmp_path / "n.h5")],
             "'hand_synergies' column must have shape (50, 3)")
    assert not (tmp_path / "n.h5").exists()


@pytest.mark.parametrize("signal_name", ["SIGINT", "SIGTERM"])
def test_map_stopped_mid_placement_says_one_line_and_leaves_its_existing_output_as_it_was(tmp_path, signal_name):
    """Ctrl-C (SIGINT to the whole process group, as a terminal sends it) or SIGTERM once the first grasp is
    placed: exit 130, one line, the output written by an earlier run byte for byte as it was, no worker left."""
    import signal
    import subprocess
    import sys
    import time

    from synergrasp.demonstration.synthetic import synthesize_demonstrations

    synthesize_demonstrations(tmp_path / "demo", n_subjects=1, seed=1, n_demonstrations=4)
    out = tmp_path / "robot_grasps.h5"
    out.write_bytes(b"an earlier run's output")
    process = subprocess.Popen([sys.executable, "-m", "synergrasp", "map", str(tmp_path / "demo"), "--out", str(out),
                                "--workers", "2"], stderr=subprocess.PIPE, text=True, start_new_session=True)
    for line in process.stderr:  # a line at each quarter here: the first once a grasp is placed
        if "grasps placed" in line:
            break
    if signal_name == "SIGINT":
        os.killpg(process.pid, signal.SIGINT)
    else:
        process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert err.strip().splitlines()[-1] == "synergrasp map: interrupted" and "Traceback" not in err, err
    assert out.read_bytes() == b"an earlier run's output"
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:  # the workers end within ORPHAN_POLL of their parent
        try:
            os.killpg(process.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        pytest.fail("a worker of the stopped map is still running")


def test_a_half_written_object_spec_is_refused_and_a_family_name_alone_is_its_default(tmp_path, capsys):
    for spec, message in (("sphere:", "has an empty item"), ("box:length=0.1", "does not give width, height"),
                          ("cylinder:diameter=0.05,,height=0.2", "has an empty item")):
        _refused(capsys, ["objects", "--export", spec, "--out", str(tmp_path / "x.obj")], message)
        assert not (tmp_path / "x.obj").exists()
    from synergrasp.objects import get_object

    assert get_object("box").half_extents == get_object("box:length=0.1,width=0.05,height=0.15").half_extents


@pytest.mark.parametrize("command", [["render", "--hand", "{hand}", "--out", "{out}.png"],
                                     ["generate", "--hand", "{hand}", "--positions", "1", "--orientations", "1",
                                      "--out", "{out}.h5"]])
def test_an_mjcf_hand_with_a_word_for_a_number_or_no_actuators_is_refused_in_one_line(tmp_path, capsys, command):
    import re

    from synergrasp.robots import MODELS_DIR

    text, sidecar = (MODELS_DIR / "barrett.xml").read_text(), (MODELS_DIR / "barrett.toml").read_text()
    at = text.index('pos="') + len('pos="')
    hands = {"word": (text[:at] + "up " + text[at:], "bad format in attribute 'pos'"),
             "no_actuators": (re.sub(r"<actuator>.*?</actuator>", "", text, flags=re.S), "available: none")}
    for name, (xml, message) in hands.items():
        (tmp_path / f"{name}.xml").write_text(xml)
        (tmp_path / f"{name}.toml").write_text(sidecar)
        out = tmp_path / f"out_{name}"
        _refused(capsys, [part.format(hand=tmp_path / f"{name}.xml", out=out) for part in command], message)
        assert not list(tmp_path.glob("out_*"))
