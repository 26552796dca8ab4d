"""ROS 1 bags for ROS 2 tools: a bag written by ``rosbag record`` (``ros experiment --bag``) converted by rosbags
(pure Python, PyPI) into a ROS 2 bag (sqlite3 storage) or an MCAP one, with no ROS installed.

The bag holds each connection's message definition, our ``synergrasp_msgs`` types too, so the converted bag can be
read by ROS 2 tools and by rosbags with the definitions it carries.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from synergrasp.errors import DependencyError, FileFormatError

STORAGES = {"ros2": "sqlite3", "mcap": "mcap"}
"""``--to`` -> the rosbag2 storage plugin."""


def export_bag(bag: str | os.PathLike[str], out: str | os.PathLike[str], to: str) -> int:
    """Write the ROS 1 bag ``bag`` as a ROS 2 bag folder ``out`` (``to``: ``ros2`` for sqlite3 storage, ``mcap``
    for MCAP), written beside and moved into place whole; returns the number of messages.

    Raises:
        DependencyError: rosbags is not installed. FileFormatError: ``bag`` is not a readable ROS 1 bag, or ``out``
            exists.
    """
    try:
        from rosbags.convert import ConverterError, convert
        from rosbags.rosbag2 import Reader
    except ImportError:
        raise DependencyError("rosbags is not installed: pip install 'synergrasp[ros]'") from None
    if to not in STORAGES:
        raise FileFormatError(f"unknown bag format {to!r}; known: {', '.join(STORAGES)}")
    source, target = Path(bag), Path(out)
    if not source.is_file():
        raise FileFormatError(f"bag {source} does not exist")
    if target.exists():
        raise FileFormatError(f"{target} exists; give a new folder for the exported bag")
    partial = target.with_name(f".{target.name}.partial")
    shutil.rmtree(partial, ignore_errors=True)
    try:
        convert([source], partial, STORAGES[to], 8, None, "none", None, None, [], [], [], [])
    except ConverterError as error:
        shutil.rmtree(partial, ignore_errors=True)
        raise FileFormatError(f"cannot convert {source}: {' '.join(str(error).split())}") from None
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise
    with Reader(partial) as reader:
        count = int(reader.message_count)
    partial.rename(target)
    return count
