"""HDF5 formats and atomic writing: round trips, validation on read and write, no half-written files."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import h5py
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import synergrasp.io.grasps as grasps_module
from synergrasp.errors import FileFormatError, InvalidParameterError
from synergrasp.grasp.record import GraspSet, concatenate_grasps, empty_grasp_set
from synergrasp.io import (
    GMMArrays,
    GraspWriter,
    ModelData,
    PCAArrays,
    atomic_open,
    atomic_path,
    read_grasps,
    read_model,
    write_grasps,
    write_model,
)

JOINTS = ("spread", "f1_proximal", "f1_distal")


def make_grasps(count: int = 6, seed: int = 0, optional: bool = True) -> GraspSet:
    rng = np.random.default_rng(seed)
    columns = dict(
        position=rng.normal(size=(count, 3)),
        rotation=Rotation.random(count, random_state=seed).as_matrix(),
        joints=rng.uniform(0, 2, size=(count, len(JOINTS))),
        feasible=rng.random(count) < 0.5,
        epsilon=rng.random(count),
        volume=rng.random(count),
        penetration=rng.random(count) * 1e-3,
        contacts=rng.integers(0, 6, count),
    )
    if optional:
        columns |= dict(
            synergies=rng.normal(size=(count, 2)),
            init_position=rng.normal(size=(count, 3)),
            init_rotation=Rotation.random(count, random_state=seed + 1).as_matrix(),
            iterations=rng.integers(1, 100, count),
            log_likelihood=rng.normal(size=count),
            reached=rng.random(count) < 0.5,
            success=rng.random(count) < 0.5,
            extra={"palm_distance": rng.random(count), "site_contact": rng.random((count, 4)) < 0.5},
        )
    attrs = {"friction": 0.5, "cone_edges": 8, "contact_tolerance": 0.002, "flag": True, "sites": ("a", "b")}
    return GraspSet(hand="barrett", object="sphere:diameter=0.06", joint_names=JOINTS, attrs=attrs, **columns)


def assert_same_grasps(actual: GraspSet, expected: GraspSet) -> None:
    assert (actual.hand, actual.object, actual.joint_names) == (expected.hand, expected.object, expected.joint_names)
    assert actual.columns().keys() == expected.columns().keys()
    for name, column in expected.columns().items():
        np.testing.assert_array_equal(actual.columns()[name], column, err_msg=name)
        assert actual.columns()[name].dtype == column.dtype, name


def edit(path: Path, change) -> None:
    with h5py.File(path, "a") as handle:
        change(handle)


def temporary_files(directory: Path) -> list[str]:
    return [name for name in os.listdir(directory) if ".tmp" in name]


# --- grasp file -------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("optional", [True, False])
def test_grasp_file_round_trip(tmp_path, optional):
    grasps = make_grasps(optional=optional)
    write_grasps(tmp_path / "g.h5", grasps, attrs={"command": "synergrasp generate"})
    back = read_grasps(tmp_path / "g.h5")
    assert_same_grasps(back, grasps)
    assert back.attrs == {**grasps.attrs, "command": "synergrasp generate"}
    assert isinstance(back.attrs["cone_edges"], int) and isinstance(back.attrs["flag"], bool)


def test_grasp_file_layout_follows_the_design(tmp_path):
    write_grasps(tmp_path / "g.h5", make_grasps(count=4))
    with h5py.File(tmp_path / "g.h5", "r") as handle:
        assert handle.attrs["format"] == "synergrasp.grasps" and handle.attrs["version"] == 1
        assert handle.attrs["hand"] == "barrett" and handle.attrs["object"] == "sphere:diameter=0.06"
        assert handle["rotation"].shape == (4, 3, 3) and handle["joints"].shape == (4, 3)
        assert list(handle["joint_names"].asstr()[()]) == list(JOINTS)
        assert handle["feasible"].dtype == bool and handle["contacts"].dtype.kind == "i"


def test_empty_grasp_set_round_trip(tmp_path):
    empty = empty_grasp_set("barrett", "sphere", JOINTS, {"friction": 0.5})
    write_grasps(tmp_path / "e.h5", empty)
    back = read_grasps(tmp_path / "e.h5")
    assert len(back) == 0 and back.joints.shape == (0, 3)
    assert_same_grasps(back, empty)


def test_select_and_concatenate_restore_the_set():
    grasps = make_grasps(count=7)
    parts = [grasps.select(slice(0, 3)), grasps.select(np.array([3, 4])), grasps.select(np.arange(7) >= 5)]
    assert [len(part) for part in parts] == [3, 2, 2]
    assert_same_grasps(concatenate_grasps(parts), grasps)


def test_concatenate_rejects_other_joint_order():
    grasps = make_grasps(optional=False)
    other = GraspSet(**{**{name: getattr(grasps, name) for name in grasps.columns()}, "hand": grasps.hand,
                        "object": grasps.object, "joint_names": JOINTS[::-1]})
    with pytest.raises(InvalidParameterError, match="joint names"):
        concatenate_grasps([grasps, other])


def test_improper_rotation_rejected_on_construction_write_and_read(tmp_path):
    grasps = make_grasps()
    columns = {name: getattr(grasps, name) for name in ("position", "joints", "feasible", "epsilon", "volume",
                                                         "penetration", "contacts")}
    reflected = grasps.rotation.copy()
    reflected[2] = np.diag([1.0, 1.0, -1.0])
    with pytest.raises(InvalidParameterError, match="'rotation'.*row 2"):
        GraspSet(hand="h", object="o", joint_names=JOINTS, rotation=reflected, **columns)
    grasps.rotation[1] *= 1.01  # modified in place after construction: not orthonormal
    with pytest.raises(FileFormatError, match=r"^.*bad\.h5: .*'rotation'.*row 1"):
        write_grasps(tmp_path / "bad.h5", grasps)
    assert not (tmp_path / "bad.h5").exists()

    path = tmp_path / "g.h5"
    write_grasps(path, make_grasps())
    edit(path, lambda handle: handle["rotation"].__setitem__(3, np.diag([-1.0, -1.0, -1.0])))
    with pytest.raises(FileFormatError, match="'rotation'.*row 3"):
        read_grasps(path)


@pytest.mark.parametrize("column", ["epsilon", "position", "joints", "penetration"])
def test_non_finite_required_column_rejected(tmp_path, column):
    path = tmp_path / "g.h5"
    write_grasps(path, make_grasps())

    def poison(handle):
        data = handle[column][()]
        data.reshape(len(data), -1)[4, 0] = np.nan
        handle[column][...] = data

    edit(path, poison)
    with pytest.raises(FileFormatError, match=f"{column!r}.*finite.*row 4"):
        read_grasps(path)
    grasps = make_grasps()
    getattr(grasps, column).reshape(len(grasps), -1)[0, 0] = np.inf
    with pytest.raises(FileFormatError, match=f"{column!r}.*finite"):
        write_grasps(tmp_path / "inf.h5", grasps)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda handle: handle.attrs.__setitem__("format", "something.else"), "not a synergrasp.grasps file"),
        (lambda handle: handle.attrs.__delitem__("format"), "no 'format' attribute"),
        (lambda handle: handle.attrs.__setitem__("version", 2), "version 2 is not supported"),
        (lambda handle: handle.attrs.__delitem__("hand"), "'hand' is missing"),
        (lambda handle: handle.__delitem__("rotation"), "'rotation' is missing"),
        (lambda handle: handle.__delitem__("joint_names"), "'joint_names' is missing"),
        (lambda handle: (handle.__delitem__("joints"), handle.create_dataset("joints", data=np.zeros((5, 3)))),
         r"'joints'.*shape \(N, 3\) with N = 6"),
        (lambda handle: (handle.__delitem__("joints"), handle.create_dataset("joints", data=np.zeros((6, 2)))),
         r"'joints'.*shape \(N, 3\)"),
        (lambda handle: (handle.__delitem__("contacts"), handle.create_dataset("contacts", data=np.zeros(6))),
         "'contacts'.*integer"),
        (lambda handle: (handle.__delitem__("synergies"), handle.create_dataset("synergies", data=np.zeros((2, 2)))),
         "'synergies'"),
        (lambda handle: handle.create_dataset("my_column", data=np.zeros(3)), "'my_column'.*6 rows"),
    ],
)
def test_invalid_grasp_file_rejected_with_one_line_naming_the_file(tmp_path, change, message):
    path = tmp_path / "g.h5"
    write_grasps(path, make_grasps())
    edit(path, change)
    with pytest.raises(FileFormatError, match=message) as caught:
        read_grasps(path)
    text = str(caught.value)
    assert text.startswith(str(path) + ": ") and "\n" not in text


def test_non_hdf5_and_missing_files_rejected(tmp_path):
    text_file = tmp_path / "notes.h5"
    text_file.write_text("position,rotation\n1,2\n")
    with pytest.raises(FileFormatError, match="notes.h5: not an HDF5 file"):
        read_grasps(text_file)
    with pytest.raises(FileFormatError, match="missing.h5: no such file"):
        read_grasps(tmp_path / "missing.h5")
    with pytest.raises(FileFormatError, match="not an HDF5 file"):
        read_model(text_file)


def test_grasp_and_model_files_are_not_confused(tmp_path):
    write_grasps(tmp_path / "g.h5", make_grasps())
    write_model(tmp_path / "m.h5", make_model())
    with pytest.raises(FileFormatError, match="not a synergrasp.grasps file .*'synergrasp.model'"):
        read_grasps(tmp_path / "m.h5")
    with pytest.raises(FileFormatError, match="not a synergrasp.model file .*'synergrasp.grasps'"):
        read_model(tmp_path / "g.h5")


def test_reserved_or_unstorable_attrs_rejected(tmp_path):
    with pytest.raises(FileFormatError, match="'hand'"):
        write_grasps(tmp_path / "g.h5", make_grasps(), attrs={"hand": "other"})
    with pytest.raises(FileFormatError, match="'nested'"):
        write_grasps(tmp_path / "g.h5", make_grasps(), attrs={"nested": {"a": 1}})
    assert not (tmp_path / "g.h5").exists()


# --- atomic writing ---------------------------------------------------------------------------------------------


def test_failed_write_leaves_no_file_and_no_temporary(tmp_path, monkeypatch):
    def explode(*args, **kwargs):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(grasps_module, "write_strings", explode)
    with pytest.raises(RuntimeError, match="disk on fire"):
        write_grasps(tmp_path / "g.h5", make_grasps())
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_failed_write_keeps_existing_file_untouched(tmp_path, monkeypatch, error):
    path = tmp_path / "g.h5"
    write_grasps(path, make_grasps(seed=1))
    before = path.read_bytes()

    def explode(*args, **kwargs):
        raise error()

    monkeypatch.setattr(grasps_module, "write_strings", explode)
    with pytest.raises(error):
        write_grasps(path, make_grasps(seed=2))
    assert path.read_bytes() == before
    assert temporary_files(tmp_path) == []
    assert_same_grasps(read_grasps(path), make_grasps(seed=1))


def test_atomic_path_replaces_only_on_success(tmp_path):
    path = tmp_path / "out.txt"
    path.write_text("old")
    with pytest.raises(ValueError):
        with atomic_path(path) as temporary:
            assert temporary.parent == tmp_path and temporary.suffix == ".txt" and temporary != path
            temporary.write_text("half")
            raise ValueError("stop")
    assert path.read_text() == "old" and temporary_files(tmp_path) == []
    with atomic_open(path) as stream:
        stream.write("new")
        assert path.read_text() == "old"  # not visible before the block ends
    assert path.read_text() == "new" and temporary_files(tmp_path) == []


def test_atomic_file_gets_ordinary_permissions(tmp_path):
    with atomic_open(tmp_path / "a.bin", "wb") as stream:
        stream.write(b"x")
    (tmp_path / "b.bin").write_bytes(b"x")
    assert stat.S_IMODE((tmp_path / "a.bin").stat().st_mode) == stat.S_IMODE((tmp_path / "b.bin").stat().st_mode)


def test_atomic_path_in_missing_directory_is_a_parameter_error(tmp_path):
    with pytest.raises(InvalidParameterError, match="existing, writable directory"):
        write_grasps(tmp_path / "no_such_dir" / "g.h5", make_grasps())


# --- interrupted runs -------------------------------------------------------------------------------------------


def test_writer_keeps_finished_rows_when_interrupted(tmp_path):
    path = tmp_path / "g.h5"
    grasps = make_grasps(count=9)
    with pytest.raises(KeyboardInterrupt):
        with GraspWriter(path, hand=grasps.hand, object=grasps.object, joint_names=JOINTS, attrs=grasps.attrs,
                         checkpoint_interval=None) as writer:
            writer.append(grasps.select(slice(0, 4)))
            writer.append(grasps.select(slice(4, 6)))
            raise KeyboardInterrupt
    back = read_grasps(path)
    assert back.attrs["complete"] is False
    assert_same_grasps(back, grasps.select(slice(0, 6)))

    # resume: the rows read back, then the rest
    with GraspWriter(path, hand=grasps.hand, object=grasps.object, joint_names=JOINTS, attrs=grasps.attrs) as writer:
        writer.append(back)
        writer.append(grasps.select(slice(6, 9)))
    final = read_grasps(path)
    assert final.attrs["complete"] is True and final.attrs["friction"] == 0.5
    assert_same_grasps(final, grasps)


def test_writer_checkpoints_hold_every_finished_row(tmp_path):
    path = tmp_path / "g.h5"
    grasps = make_grasps(count=5)
    writer = GraspWriter(path, hand=grasps.hand, object=grasps.object, joint_names=JOINTS, checkpoint_interval=0)
    for row in range(5):
        writer.append(grasps.select(slice(row, row + 1)))
        on_disk = read_grasps(path)
        assert len(on_disk) == row + 1 and on_disk.attrs["complete"] is False
        np.testing.assert_array_equal(on_disk.position, grasps.position[: row + 1])
    writer.close()
    assert read_grasps(path).attrs["complete"] is True
    with pytest.raises(InvalidParameterError, match="closed"):
        writer.append(grasps)


def test_writer_rejects_incompatible_chunks_and_writes_empty_runs(tmp_path):
    grasps = make_grasps(count=3)
    with GraspWriter(tmp_path / "g.h5", hand=grasps.hand, object=grasps.object, joint_names=JOINTS) as writer:
        writer.append(grasps)
        with pytest.raises(InvalidParameterError, match="same columns"):
            writer.append(make_grasps(count=2, optional=False))
    assert len(read_grasps(tmp_path / "g.h5")) == 3
    with GraspWriter(tmp_path / "none.h5", hand="barrett", object="sphere", joint_names=JOINTS):
        pass
    assert len(read_grasps(tmp_path / "none.h5")) == 0
    with pytest.raises(RuntimeError):
        with GraspWriter(tmp_path / "never.h5", hand="barrett", object="sphere", joint_names=JOINTS):
            raise RuntimeError
    assert not (tmp_path / "never.h5").exists()


# --- model file -------------------------------------------------------------------------------------------------


def make_model(method: str = "synergy", seed: int = 0) -> ModelData:
    rng = np.random.default_rng(seed)
    components, size, joints, synergies = 3, 5, 4, 2
    factors = rng.normal(size=(components, size, size))
    covariances = factors @ factors.transpose(0, 2, 1) + np.eye(size)
    weights = rng.random(components)
    gmm = GMMArrays(weights=weights / weights.sum(), means=rng.normal(size=(components, size)),
                    covariances=covariances)
    axes = np.linalg.qr(rng.normal(size=(joints, joints)))[0][:synergies]
    pca = PCAArrays(mean=rng.normal(size=joints), components=axes, explained_variance=np.array([2.0, 1.0]),
                    explained_variance_ratio=np.array([0.6, 0.3]))
    return ModelData(
        method=method, hand="barrett", object="spray_flask", feature_names=("o1", "o2", "h", "s1", "s2"),
        gmm=gmm, joint_names=("j1", "j2", "j3", "j4"), pca=pca if method == "synergy" else None,
        threshold=-12.5 if method == "synergy" else None, feature_offset=rng.normal(size=size),
        feature_scale=rng.uniform(0.5, 2, size=size), arrays={"bic": rng.normal(size=8)},
        groups={"gmr": {"input_columns": np.arange(3), "output_columns": np.arange(3, 5)}},
        attrs={"n_components": components, "covariance_type": "full", "bic_rule": "standard"},
    )


@pytest.mark.parametrize("method", ["synergy", "gmr"])
def test_model_file_round_trip(tmp_path, method):
    model = make_model(method)
    write_model(tmp_path / "m.h5", model)
    back = read_model(tmp_path / "m.h5")
    for name in ("method", "hand", "object", "feature_names", "joint_names", "threshold", "attrs"):
        assert getattr(back, name) == getattr(model, name), name
    for part in ("gmm", "pca"):
        if getattr(model, part) is None:
            assert getattr(back, part) is None
            continue
        for name in getattr(model, part).__dataclass_fields__:
            np.testing.assert_array_equal(getattr(getattr(back, part), name), getattr(getattr(model, part), name))
    np.testing.assert_array_equal(back.feature_offset, model.feature_offset)
    np.testing.assert_array_equal(back.feature_scale, model.feature_scale)
    np.testing.assert_array_equal(back.arrays["bic"], model.arrays["bic"])
    assert back.groups.keys() == {"gmr"}
    np.testing.assert_array_equal(back.groups["gmr"]["output_columns"], [3, 4])


def test_model_layout_follows_the_design(tmp_path):
    write_model(tmp_path / "m.h5", make_model())
    with h5py.File(tmp_path / "m.h5", "r") as handle:
        assert handle.attrs["format"] == "synergrasp.model" and handle.attrs["version"] == 1
        assert set(handle["pca"]) == {"mean", "components", "explained_variance", "explained_variance_ratio"}
        assert set(handle["gmm"]) == {"weights", "means", "covariances"}
        assert handle["threshold"].shape == ()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda handle: handle["gmm/covariances"].__setitem__(0, -np.eye(5)), "positive definite"),
        (lambda handle: handle["gmm/weights"].__setitem__(0, 5.0), "sum to 1"),
        (lambda handle: handle["gmm/means"].__setitem__((0, 0), np.nan), "'gmm/means'.*finite"),
        (lambda handle: handle.__delitem__("gmm/means"), "gmm/means is missing"),
        (lambda handle: handle.__delitem__("pca"), "needs the 'pca'"),
        (lambda handle: handle.__delitem__("threshold"), "'threshold'"),
        (lambda handle: handle.attrs.__setitem__("method", "magic"), "'method'"),
        (lambda handle: handle.attrs.__setitem__("version", 3), "version 3"),
        (lambda handle: (handle.__delitem__("feature_names"), handle.create_dataset(
            "feature_names", data=np.array(["a", "b"], dtype=h5py.string_dtype()))), "5 features"),
        (lambda handle: handle["feature_scale"].__setitem__(1, 0.0), "'feature_scale'.*positive"),
    ],
)
def test_invalid_model_file_rejected(tmp_path, change, message):
    path = tmp_path / "m.h5"
    write_model(path, make_model())
    edit(path, change)
    with pytest.raises(FileFormatError, match=message) as caught:
        read_model(path)
    assert str(caught.value).startswith(str(path) + ": ") and "\n" not in str(caught.value)


def test_failed_model_write_keeps_existing_file(tmp_path, monkeypatch):
    import synergrasp.io.model as model_module

    path = tmp_path / "m.h5"
    write_model(path, make_model(seed=1))
    before = path.read_bytes()
    monkeypatch.setattr(model_module, "write_strings", lambda *args: (_ for _ in ()).throw(OSError("full")))
    with pytest.raises(OSError, match="full"):
        write_model(path, make_model(seed=2))
    assert path.read_bytes() == before and temporary_files(tmp_path) == []


def test_a_file_starts_with_the_checksum_of_the_rest_and_a_damaged_one_is_refused_in_one_line(tmp_path):
    """What synergrasp writes carries a CRC-32 of itself in HDF5's user block; a file edited since (h5py) is read
    after a child process has read it whole; one that kills that process, or is cut short, is refused."""
    import zlib

    from synergrasp.io import _hdf5

    path = tmp_path / "g.h5"
    write_grasps(path, make_grasps())
    data = path.read_bytes()
    block = data[:_hdf5.USER_BLOCK].rstrip(b"\0").decode().rstrip("\n")
    assert block == f"synergrasp-checksum crc32={zlib.crc32(data[_hdf5.USER_BLOCK:]):08x} " \
                    f"length={len(data) - _hdf5.USER_BLOCK}"
    assert _hdf5._checksum_matches(path)
    edit(path, lambda handle: handle.attrs.__setitem__("note", "edited with h5py"))
    assert not _hdf5._checksum_matches(path)
    assert read_grasps(path).attrs["note"] == "edited with h5py"  # through the child's read
    short = tmp_path / "short.h5"
    short.write_bytes(data[: len(data) // 2])
    with pytest.raises(FileFormatError) as error:
        read_grasps(short)
    assert str(error.value).startswith(f"{short}: ") and "\n" not in str(error.value)


def test_a_file_that_crashes_the_reading_process_is_refused_in_one_line(tmp_path, monkeypatch):
    from synergrasp.io import _hdf5

    path = tmp_path / "g.h5"
    write_grasps(path, make_grasps())
    edit(path, lambda handle: handle.attrs.__setitem__("note", "edited"))
    monkeypatch.setattr(_hdf5, "_PROBE", "import os, signal; os.kill(os.getpid(), signal.SIGSEGV)")
    with pytest.raises(FileFormatError, match=r"g\.h5: damaged: it crashes HDF5$"):
        read_grasps(path)
