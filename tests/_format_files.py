"""One valid file of each of synergrasp's file formats, made by the writers the commands use, and the reader of
each: what the fuzz suite mutates and reads back."""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable
from pathlib import Path

import numpy as np


def _readers() -> dict[str, Callable[[Path], object]]:
    from synergrasp.demonstration.mvnx import read_mvnx
    from synergrasp.ensemble.files import read_mnn
    from synergrasp.io import read_grasps, read_model
    from synergrasp.io.dataset_index import read_index
    from synergrasp.io.demonstration import read_hand_recording
    from synergrasp.io.robot_grasps import read_robot_grasps
    from synergrasp.robots import load_robot

    return {"grasps": read_grasps, "synthesis": read_grasps, "model": read_model,
            "demonstration": read_hand_recording, "robot_grasps": read_robot_grasps, "networks": read_mnn,
            "index": read_index, "mvnx": read_mvnx, "mjcf": lambda path: load_robot(str(path))}


READERS = _readers()
"""Format name -> the function that reads a file of it."""
HDF5_FORMATS = ("grasps", "synthesis", "model", "demonstration", "robot_grasps", "networks", "index")
TEXT_FORMATS = ("mvnx", "mjcf")


def make_format_files(folder: Path) -> dict[str, Path]:
    """A valid file of each format in ``folder``: format name -> path."""
    from synergrasp.demonstration.synthetic import synthesize_demonstrations
    from synergrasp.ensemble import HandCoupling, train_grasp_networks
    from synergrasp.ensemble.files import write_mnn
    from synergrasp.cli import main
    from synergrasp.io.dataset_index import DatasetIndex, IndexRow, write_index
    from synergrasp.io.robot_grasps import write_robot_grasps
    from synergrasp.robots import MODELS_DIR, load_robot

    from _mnn_data import synthetic_robot_grasps

    folder.mkdir(parents=True, exist_ok=True)
    files = {name: folder / f"{name}.h5" for name in HDF5_FORMATS}
    for arguments in (["generate", "--hand", "barrett", "--object", "sphere:diameter=0.07", "--positions", "4",
                       "--orientations", "4", "--restarts", "1", "--workers", "1", "--out", files["grasps"]],
                      ["learn", files["grasps"], "--rows", "feasible", "--workers", "1", "--out", files["model"]],
                      ["synthesize", files["model"], "--trials", "2", "--out", files["synthesis"]]):
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            assert main([str(part) for part in arguments] + ["--quiet"] * (arguments[0] != "learn")) == 0
    files["demonstration"], _ = synthesize_demonstrations(folder / "demo", n_subjects=1, seed=1, n_demonstrations=4)
    files["mvnx"] = sorted((folder / "demo").glob("*.mvnx"))[0]
    robot_grasps = synthetic_robot_grasps()
    write_robot_grasps(files["robot_grasps"], robot_grasps)
    write_mnn(files["networks"], train_grasp_networks(robot_grasps, HandCoupling.from_robot(load_robot("schunk_svh")),
                                                      2))
    rows = tuple(IndexRow(object=f"sphere:diameter=0.0{k}", key=f"sphere-{k}", stage="generate",
                          file=f"objects/sphere-{k}/generate.h5", status="done", grasps=4, feasible=3, held=-1,
                          seconds=float(k), settings="abc", error="") for k in range(5, 8))
    write_index(files["index"], DatasetIndex("barrett", rows, "2026-12-24T00:00:00Z"))
    for suffix in (".xml", ".toml"):  # the hand and its sidecar
        (folder / f"barrett{suffix}").write_text((MODELS_DIR / f"barrett{suffix}").read_text())
    files["mjcf"] = folder / "barrett.xml"
    return files


def float_datasets(path: Path) -> list[str]:
    """The names of the floating-point datasets of an HDF5 file (groups walked)."""
    import h5py

    names: list[str] = []
    with h5py.File(path, "r") as handle:
        handle.visititems(lambda name, node: names.append(name) if isinstance(node, h5py.Dataset)
                          and node.dtype.kind == "f" and node.size else None)
    return sorted(names)


def poison(path: Path, dataset: str, value: float, position: int = 0) -> None:
    """Set element ``position`` (flat, modulo the size) of ``dataset`` of the HDF5 file at ``path`` to ``value``
    (and write the file's checksum block again, as a faulty writer would have)."""
    import h5py

    from synergrasp.io._hdf5 import stamp_checksum

    with h5py.File(path, "r+") as handle:
        data = np.array(handle[dataset])
        flat = data.reshape(-1)
        flat[position % flat.size] = value
        handle[dataset][...] = data
    stamp_checksum(path)


def hdf5_nodes(path: Path) -> tuple[list[str], list[tuple[str, str]]]:
    """The datasets of an HDF5 file and its (node, attribute) pairs, sorted (groups walked; "/" is the root)."""
    import h5py

    datasets: list[str] = []
    attributes: list[tuple[str, str]] = []
    with h5py.File(path, "r") as handle:
        attributes += [("/", name) for name in handle.attrs]

        def visit(name: str, node: object) -> None:
            if isinstance(node, h5py.Dataset):
                datasets.append(name)
            attributes.extend((name, key) for key in node.attrs)

        handle.visititems(visit)
    return sorted(datasets), sorted(attributes)


MUTATIONS = ("value", "drop", "rows", "reshape", "text", "empty", "attribute_drop", "attribute_value", "bytes",
             "truncate")
"""What :func:`mutate_hdf5` can do to a file."""


def mutate_hdf5(path: Path, kind: str, target: int, value: object, offset: int) -> None:
    """Change the HDF5 file at ``path`` in place: ``kind`` (``MUTATIONS``) applied to the dataset or attribute
    numbered ``target`` (modulo their count), with ``value`` (a number, text, bytes) and ``offset`` (an element,
    a row count or a byte position, modulo what there is). A change made through h5py gets a new checksum block, as
    if a faulty writer had written the file (so the readers' own checks are what is tried); a change of bytes does
    not (what a damaged disk or a cut-short copy does)."""
    from synergrasp.io._hdf5 import stamp_checksum

    _mutate_hdf5(path, kind, target, value, offset)
    if kind not in ("bytes", "truncate"):
        stamp_checksum(path)


def _mutate_hdf5(path: Path, kind: str, target: int, value: object, offset: int) -> None:
    import h5py

    if kind in ("bytes", "truncate"):
        data = bytearray(path.read_bytes())
        at = offset % len(data)
        if kind == "truncate":
            del data[at:]
        else:
            patch = value if isinstance(value, bytes) and value else b"\xff"
            data[at:at + len(patch)] = patch
        path.write_bytes(bytes(data))
        return
    datasets, attributes = hdf5_nodes(path)
    with h5py.File(path, "r+") as handle:
        if kind.startswith("attribute"):
            node, name = attributes[target % len(attributes)]
            if kind == "attribute_drop":
                del handle[node].attrs[name]
            else:
                handle[node].attrs[name] = value
            return
        if kind == "empty":  # every dataset cut to zero rows: a file that is consistent but holds nothing
            for name in datasets:
                data = handle[name][()]
                if np.ndim(data):
                    del handle[name]
                    handle.create_dataset(name, data=data[:0])
            return
        name = datasets[target % len(datasets)]
        data = handle[name][()]
        del handle[name]
        if kind == "drop":
            return
        if kind == "value" and np.ndim(data) and np.size(data) and np.asarray(data).dtype.kind in "biuf":
            data = np.array(data, dtype=np.float64 if isinstance(value, float) else data.dtype)
            data.reshape(-1)[offset % data.size] = value if isinstance(value, (int, float)) else 0
        elif kind == "rows" and np.ndim(data):
            data = data[: offset % max(len(data), 1)]
        elif kind == "reshape":
            data = np.reshape(data, (-1,) + (1,) * (offset % 3))
        elif kind == "text":
            data = np.array([str(value)] * max(int(np.size(data)), 1), dtype=object).astype("S")
        handle.create_dataset(name, data=data)


def mutate_text(text: str, kind: str, start: int, length: int, insert: str) -> str:
    """A changed XML text: ``kind`` ``"delete"`` (a span), ``"replace"`` (a span by ``insert``), ``"number"`` (the
    number found at or after ``start`` by ``insert``) or ``"truncate"``."""
    import re

    at = start % max(len(text), 1)
    if kind == "truncate":
        return text[:at]
    if kind == "delete":
        return text[:at] + text[at + length:]
    if kind == "number":
        numbers = list(re.finditer(r"-?\d+(\.\d+)?(e-?\d+)?", text))
        if not numbers:
            return text
        match = numbers[start % len(numbers)]
        return text[:match.start()] + insert + text[match.end():]
    return text[:at] + insert + text[at + length:]
