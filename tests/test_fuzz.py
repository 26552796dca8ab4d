"""Bad input never crashes and never passes, searched for with hypothesis: random object specs, mutated files of
every format synergrasp reads (grasps, synthesis, model, hand demonstrations, robot grasps, networks, dataset index,
MVNX, MJCF), through every reader and through the commands that read them. The only outcomes allowed are a valid
result or synergrasp's one-line error (a ``SynergraspError``; from the command line, exit 2 and one line on stderr,
no output file).

``pytest -m fuzz`` runs this suite alone. The default hypothesis profile (``ci``, in ``conftest.py``) runs a few
examples a test, derandomized, so CI is the same every run; ``pytest -m fuzz --hypothesis-profile long`` runs many
more, random ones (docs/reliability.md has the counts of such a run).
"""

from __future__ import annotations

import contextlib
import io
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from _format_files import (HDF5_FORMATS, MUTATIONS, READERS, float_datasets, make_format_files, mutate_hdf5,
                           mutate_text, poison)
from synergrasp.cli import main
from synergrasp.errors import SynergraspError

pytestmark = pytest.mark.fuzz

MAY_BE_NON_FINITE = {("networks", "hand_network/train_mse"), ("networks", "hand_network/validation_mse"),
                     ("networks", "arm_network/train_mse"), ("networks", "arm_network/validation_mse"),
                     ("networks", "hand_coupling/motor_lower"), ("networks", "hand_coupling/motor_upper")}
"""Datasets whose format gives a non-finite value a meaning: NaN "not measured" (a network's validation error
without validation rows), an infinity "no limit". (A grasp file's physics measures, ``sim_*``, may be infinite
too: "not run"; the files here have none.)"""

_FILES: dict[str, Path] = {}


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    """One valid file of each format (made once: the examples copy them)."""
    if not _FILES:
        _FILES.update(make_format_files(tmp_path_factory.mktemp("formats")))
    return _FILES


def _outcome(read, path: Path) -> str:
    """"read" or "refused": anything else (another exception) fails the test."""
    try:
        read(path)
    except SynergraspError as error:
        assert "\n" not in str(error), str(error)
        return "refused"
    return "read"


def test_the_valid_files_are_read(files):
    assert {name: _outcome(READERS[name], path) for name, path in files.items()} == dict.fromkeys(files, "read")


@pytest.mark.parametrize("name", HDF5_FORMATS)
def test_every_non_finite_number_in_a_file_is_refused(files, name, tmp_path):
    """A NaN or an infinity in any floating-point dataset of any format is refused on read, but where the format
    gives it a meaning (``MAY_BE_NON_FINITE``)."""
    outcomes = {}
    for dataset in float_datasets(files[name]):
        for value in (np.nan, np.inf, -np.inf):
            copy = tmp_path / f"{name}.h5"
            shutil.copy(files[name], copy)
            poison(copy, dataset, value, position=1)
            outcomes[(dataset, str(value))] = _outcome(READERS[name], copy)
    assert outcomes, "no floating-point dataset to poison"
    accepted = {dataset for (dataset, _), outcome in outcomes.items() if outcome == "read"}
    assert accepted <= {dataset for format_name, dataset in MAY_BE_NON_FINITE if format_name == name}


VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-2**63, 2**63 - 1),
                   st.text(max_size=12), st.binary(min_size=1, max_size=24), st.booleans())


def _mutated_copy(source: Path, folder: Path, name: str, kind: str, target: int, value: object,
                  offset: int) -> Path:
    copy = folder / name
    shutil.copy(source, copy)
    try:
        mutate_hdf5(copy, kind, target, value, offset)
    except (TypeError, ValueError, OverflowError, KeyError):  # h5py cannot store that value there: no example
        assume(False)
    return copy


@pytest.mark.parametrize("name", HDF5_FORMATS)
@given(kind=st.sampled_from(MUTATIONS), target=st.integers(0, 10**6), value=VALUES, offset=st.integers(0, 10**9))
def test_a_mutated_file_is_read_or_refused_in_one_line(files, name, kind, target, value, offset):
    with tempfile.TemporaryDirectory() as folder:
        _outcome(READERS[name], _mutated_copy(files[name], Path(folder), f"{name}.h5", kind, target, value, offset))


def _run(arguments: list[str]) -> tuple[int, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(arguments)
    return code, err.getvalue()


COMMANDS = {
    "grasps": ["learn", "{file}", "--out", "{out}", "--rows", "feasible", "--components", "2", "--workers", "1"],
    "synthesis": ["evaluate", "{file}", "--json"],
    "model": ["synthesize", "{file}", "--trials", "2", "--out", "{out}", "--quiet"],
    "demonstration": ["inspect", "{file}", "--json"],
    "robot_grasps": ["mnn", "train", "{file}", "--nets", "2", "--out", "{out}"],
    "networks": ["mnn", "predict", "{file}", "--object", "sphere:diameter=0.06", "--grasp", "power", "--json"],
    "index": ["dataset", "--status", "{folder}", "--json"],
}
"""A command reading each format, cheap enough to run on every example."""


@pytest.mark.parametrize("name", HDF5_FORMATS)
@given(kind=st.sampled_from(MUTATIONS), target=st.integers(0, 10**6), value=VALUES, offset=st.integers(0, 10**9))
def test_a_command_on_a_mutated_file_exits_0_or_2_with_one_line(files, name, kind, target, value, offset):
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        stored = "index.h5" if name == "index" else f"{name}.h5"
        path = _mutated_copy(files[name], folder, stored, kind, target, value, offset)
        out = folder / "out.h5"
        arguments = [part.format(file=path, out=out, folder=folder) for part in COMMANDS[name]]
        code, err = _run(arguments)
        assert code in (0, 2), err
        if code == 2:
            assert err.count("\n") == 1 and err.startswith("synergrasp "), err
            assert not out.exists()


TEXT_CHANGES = st.sampled_from(["delete", "replace", "number", "truncate"])
TEXT = st.text(st.characters(exclude_categories=("Cs",)), max_size=8)
"""Text a file or a command line can hold (no lone surrogates: they have no UTF-8 bytes)."""
INSERTS = st.one_of(st.sampled_from(["nan", "inf", "-inf", "1e400", "-1", "0", "1e-300", "x", "<", "\"", "&", ""]),
                    TEXT)


@given(kind=TEXT_CHANGES, start=st.integers(0, 10**8), length=st.integers(1, 400), insert=INSERTS)
def test_a_mutated_mvnx_is_read_or_refused_in_one_line(files, kind, start, length, insert):
    text = mutate_text(files["mvnx"].read_text(), kind, start, length, insert)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "arm.mvnx"
        path.write_text(text)
        if _outcome(READERS["mvnx"], path) == "read":
            recording = READERS["mvnx"](path)
            assert np.all(np.isfinite(recording.frame_rate)) and recording.frames >= 1
        code, err = _run(["inspect", str(path), "--json"])
        assert code in (0, 2) and (code == 0 or err.count("\n") == 1), err


@given(kind=TEXT_CHANGES, start=st.integers(0, 10**8), length=st.integers(1, 400), insert=INSERTS)
def test_a_mutated_mjcf_hand_is_loaded_or_refused_in_one_line(files, kind, start, length, insert):
    text = mutate_text(files["mjcf"].read_text(), kind, start, length, insert)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / files["mjcf"].name
        path.write_text(text)
        shutil.copy(files["mjcf"].with_suffix(".toml"), path.with_suffix(".toml"))  # its sidecar
        _outcome(READERS["mjcf"], path)
        code, err = _run(["robots", "--hand", str(path), "--json"])
        assert code in (0, 2) and (code == 0 or err.count("\n") == 1), err


FAMILIES = st.sampled_from(["sphere", "cylinder", "box", "spray_flask", "torus", "", "Sphere", "sphere "])
KEYS = st.sampled_from(["diameter", "height", "length", "width", "radius", "scale", "", "diameter "])
NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.sampled_from(
    ["1e300", "-0", "0x10", "1_0", "", "=", ",", ":", "?scale=2", "1e-5", "0.05"]), TEXT)


@given(family=FAMILIES, parameters=st.lists(st.tuples(KEYS, NUMBERS), max_size=4), colon=st.booleans())
def test_a_random_object_spec_is_an_object_or_one_line(family, parameters, colon):
    from synergrasp.objects import get_object
    from synergrasp.objects.spec import MAX_SIZE, MIN_SIZE

    spec = family + (":" if colon or parameters else "") + ",".join(f"{key}={value}" for key, value in parameters)
    try:
        obj = get_object(spec)
    except SynergraspError as error:
        assert "\n" not in str(error)
        return
    extents = obj.aabb.extents
    assert np.all(np.isfinite(extents)) and MIN_SIZE * 0.999 <= extents.max() <= MAX_SIZE * 1.001, spec
