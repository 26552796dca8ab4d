"""The hand demonstration file (HDF5, one grasp per row): :func:`write_hand_recording`, :func:`read_hand_recording`.

Schema: ``docs/demonstrations.md``. Attrs ``format = "synergrasp.hand_demonstrations"``, ``version = 1``,
``fingertip_names``; datasets named as the fields of :class:`~synergrasp.io.recording.HandRecording`.
"""

from __future__ import annotations

import os
from dataclasses import fields

import numpy as np

from synergrasp.errors import InvalidParameterError, NotFoundError
from synergrasp.io._hdf5 import file_error, open_for_reading, open_for_writing, read_array, read_strings, write_strings
from synergrasp.io.recording import FINGERTIP_NAMES, HandRecording
from synergrasp.objects import parse_spec

HAND_RECORDING_FORMAT = "synergrasp.hand_demonstrations"
HAND_RECORDING_VERSION = 1

_STRING_FIELDS = ("object_spec", "object_family", "grasp_type", "arm_recording")
_OPTIONAL_FIELDS = ("human_joints", "tracking_confidence")


def write_hand_recording(path: str | os.PathLike[str], recording: HandRecording) -> None:
    """Write ``recording`` to ``path`` atomically."""
    with open_for_writing(path, HAND_RECORDING_FORMAT, HAND_RECORDING_VERSION) as handle:
        write_strings(handle, "fingertip_names", FINGERTIP_NAMES)
        for field in fields(HandRecording):
            value = getattr(recording, field.name)
            if value is None:
                continue
            if field.name in _STRING_FIELDS:
                write_strings(handle, field.name, value)
            else:
                handle.create_dataset(field.name, data=np.asarray(value))


def read_hand_recording(path: str | os.PathLike[str]) -> HandRecording:
    """Read a hand demonstration file.

    Raises:
        FileFormatError: not such a file, a missing dataset, arrays of inconsistent shapes, a number that is not
            finite, or an object spec that names no object (one line, with the path).
    """
    with open_for_reading(path, HAND_RECORDING_FORMAT, HAND_RECORDING_VERSION) as handle:
        values = {}
        try:
            for field in fields(HandRecording):
                if field.name not in handle:
                    if field.name in _OPTIONAL_FIELDS:
                        continue
                    raise file_error(path, f"missing dataset {field.name!r}")
                dataset = handle[field.name]
                values[field.name] = read_strings(dataset) if field.name in _STRING_FIELDS else read_array(dataset)
            for spec in dict.fromkeys(values["object_spec"]):  # every object a demonstration names must be one
                parse_spec(spec)
            return HandRecording(**values)
        except (InvalidParameterError, NotFoundError) as error:
            raise file_error(path, str(error)) from None
