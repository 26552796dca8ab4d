"""The multiple-neural-network model file (HDF5, paper 1): :func:`write_mnn`, :func:`read_mnn`.

attrs ``format = "synergrasp.mnn"``, ``version = 1``, ``hand``, ``arm``, ``feature_names``; groups:

| group | holds |
| --- | --- |
| ``hand_network``, ``arm_network`` | an :class:`~synergrasp.ensemble.EnsembleRegressor`: ``sizes``, ``params`` (n_networks, n_parameters), ``division`` (n_networks, n_train_rows), ``input_/output_{kept, minimum, maximum}``, ``epochs``, ``best_epoch``, ``stop_reason``, ``train_mse``, ``validation_mse``; attrs ``activation``, ``random_state``, ``division_ratios``, the LM settings, ``output_names`` |
| ``hand_synergy`` | the SVH motor synergy basis (``mean``, ``components``, ``explained_variance``, ``explained_variance_ratio``) |
| ``arm_synergy`` | the Cartesian arm synergies (``position_/orientation_{mean, components, variance_ratio}``, ``orientation_reference`` (4,)) |
| ``hand_coupling`` | ``motor_names``, ``joint_names``, ``motor_to_actuated``, ``coupling``, ``offset``, ``motor_lower``, ``motor_upper`` |
| ``held_out`` | the objects kept out of training: ``object_spec``, ``features`` (n, 4), ``hand`` (n, 3), ``arm`` (n, 2) |
| ``training`` | ``object_spec``: the specs of the objects trained on (sorted, unique); optional: older files lack it |
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import h5py
import numpy as np

from synergrasp.ensemble import (ARM_OUTPUT_NAMES, FEATURE_NAMES, HAND_OUTPUT_NAMES, EnsembleRegressor, GraspNetworks,
                                 HandCoupling, HeldOut, LMSettings)
from synergrasp.errors import InvalidParameterError
from synergrasp.io._hdf5 import (file_error, open_for_reading, open_for_writing, read_array, read_attr,
                                 read_strings, write_strings)
from synergrasp.io.paths import resolved_spec, stored_spec
from synergrasp.synergy import SynergyBasis
from synergrasp.synergy.arm import CartesianSynergies

MNN_FORMAT = "synergrasp.mnn"
MNN_VERSION = 1
_NETWORKS = {"hand_network": HAND_OUTPUT_NAMES, "arm_network": ARM_OUTPUT_NAMES}
_COUPLING_STRINGS = ("motor_names", "joint_names")


def write_mnn(path: str | os.PathLike[str], networks: GraspNetworks) -> None:
    """Write ``networks`` atomically (the destination is complete or untouched)."""
    with open_for_writing(path, MNN_FORMAT, MNN_VERSION) as handle:
        handle.attrs["hand"] = stored_spec(networks.hand_name, Path(path).parent)  # relative to the file
        handle.attrs["arm"] = stored_spec(networks.arm_name, Path(path).parent)
        handle.attrs["feature_names"] = np.array(FEATURE_NAMES, dtype=h5py.string_dtype())
        for group_name, ensemble in (("hand_network", networks.hand), ("arm_network", networks.arm)):
            group = handle.create_group(group_name)
            for name, value in ensemble.to_arrays().items():
                group.create_dataset(name, data=value)
            group.attrs["activation"] = ensemble.activation
            group.attrs["random_state"] = ensemble.random_state
            group.attrs["division_ratios"] = np.asarray(ensemble.division, dtype=np.float64)
            group.attrs["output_names"] = np.array(_NETWORKS[group_name], dtype=h5py.string_dtype())
            for name, value in dataclasses.asdict(ensemble.training).items():
                group.attrs[f"lm_{name}"] = value
        for group_name, arrays in (("hand_synergy", networks.hand_synergies.to_arrays()),
                                   ("arm_synergy", networks.arm_synergies.to_arrays())):
            group = handle.create_group(group_name)
            for name, value in arrays.items():
                group.create_dataset(name, data=value)
        group = handle.create_group("hand_coupling")
        for field in dataclasses.fields(HandCoupling):
            value = getattr(networks.coupling, field.name)
            if field.name in _COUPLING_STRINGS:
                write_strings(group, field.name, value)
            else:
                group.create_dataset(field.name, data=np.asarray(value))
        group = handle.create_group("held_out")
        write_strings(group, "object_spec", networks.held_out.object_spec)
        for name in ("features", "hand", "arm"):
            group.create_dataset(name, data=getattr(networks.held_out, name))
        write_strings(handle.create_group("training"), "object_spec", networks.training_objects)


def read_mnn(path: str | os.PathLike[str]) -> GraspNetworks:
    """Read a model file; FileFormatError (one line, naming the file) when it is not a valid one."""
    with open_for_reading(path, MNN_FORMAT, MNN_VERSION) as handle:
        try:
            networks = _read(handle)
            return dataclasses.replace(networks, hand_name=resolved_spec(networks.hand_name, Path(path).parent),
                                       arm_name=resolved_spec(networks.arm_name, Path(path).parent))
        except (KeyError, InvalidParameterError, ValueError, TypeError) as error:
            problem = f"missing {error.args[0]!r}" if isinstance(error, KeyError) else str(error)
            raise file_error(path, f"invalid {MNN_FORMAT} file: {problem}") from None


def _group(handle: h5py.File, name: str) -> h5py.Group:
    if not isinstance(handle.get(name), h5py.Group):
        raise KeyError(f"group {name}")
    return handle[name]


_MAY_BE_NAN = ("train_mse", "validation_mse")
"""Datasets where NaN means "not measured" (a network trained without validation rows)."""
_MAY_BE_INFINITE = ("motor_lower", "motor_upper")
"""Datasets where an infinity means "no limit"."""


def _arrays(group: h5py.Group, strings: tuple[str, ...] = ()) -> dict:
    return {name: read_strings(data) if name in strings else
            read_array(data, allow_nan=name in _MAY_BE_NAN, allow_infinite=name in _MAY_BE_INFINITE)
            for name, data in group.items()}


def _read(handle: h5py.File) -> GraspNetworks:
    feature_names = read_attr(handle, "feature_names")
    if feature_names != FEATURE_NAMES:
        raise InvalidParameterError(f"feature_names must be {FEATURE_NAMES}, got {feature_names!r}")
    ensembles = {}
    for group_name, outputs in _NETWORKS.items():
        group = _group(handle, group_name)
        settings = LMSettings(**{f.name: read_attr(group, f"lm_{f.name}") for f in dataclasses.fields(LMSettings)})
        ensemble = EnsembleRegressor.from_arrays(_arrays(group), str(read_attr(group, "activation")),
                                                 int(read_attr(group, "random_state")), settings,
                                                 tuple(np.asarray(read_attr(group, "division_ratios")).tolist()))
        if (ensemble.input_scaling_.n_columns, ensemble.output_scaling_.n_columns) != (len(FEATURE_NAMES),
                                                                                         len(outputs)):
            raise InvalidParameterError(f"{group_name} must map {len(FEATURE_NAMES)} inputs to {len(outputs)} outputs")
        ensembles[group_name] = ensemble
    coupling_arrays = _arrays(_group(handle, "hand_coupling"), _COUPLING_STRINGS)
    coupling = HandCoupling(**{f.name: coupling_arrays[f.name] for f in dataclasses.fields(HandCoupling)})
    nu, nj = len(coupling.motor_names), len(coupling.joint_names)
    if (coupling.coupling.ndim != 2 or coupling.coupling.shape[0] != nj or coupling.offset.shape != (nj,)
            or coupling.motor_to_actuated.shape != (nu,) or coupling.motor_lower.shape != (nu,)
            or coupling.motor_upper.shape != (nu,)
            or np.any((coupling.motor_to_actuated < 0) | (coupling.motor_to_actuated >= coupling.coupling.shape[1]))):
        raise InvalidParameterError("hand_coupling arrays have inconsistent shapes")
    hand_synergies = SynergyBasis.from_arrays(_arrays(_group(handle, "hand_synergy")))
    if hand_synergies.n_joints_ != nu or hand_synergies.components_.shape[0] != len(HAND_OUTPUT_NAMES):
        raise InvalidParameterError(f"hand_synergy must hold {len(HAND_OUTPUT_NAMES)} synergies of {nu} motors")
    arm_arrays = _arrays(_group(handle, "arm_synergy"))
    shapes = {f"{part}_{name}": shape for part in ("position", "orientation")
              for name, shape in (("mean", (3,)), ("components", (3, 3)), ("variance_ratio", (3,)))}
    shapes["orientation_reference"] = (4,)
    found = {k: np.shape(v) for k, v in arm_arrays.items()}
    found.setdefault("orientation_reference", (4,))  # older files: identity reference (CartesianSynergies.from_arrays)
    if found != shapes:
        raise InvalidParameterError(f"arm_synergy must hold {', '.join(shapes)} of shapes 3, 3 x 3 and 4")
    held = _arrays(_group(handle, "held_out"), ("object_spec",))
    n = len(held["object_spec"])
    if (held["features"].shape, held["hand"].shape, held["arm"].shape) != (
            (n, len(FEATURE_NAMES)), (n, len(HAND_OUTPUT_NAMES)), (n, len(ARM_OUTPUT_NAMES))):
        raise InvalidParameterError("held_out arrays have inconsistent shapes")
    training = read_strings(_group(handle, "training")["object_spec"]) if "training" in handle else ()
    return GraspNetworks(ensembles["hand_network"], ensembles["arm_network"], hand_synergies,
                         CartesianSynergies.from_arrays(arm_arrays), coupling,
                         HeldOut(held["object_spec"], held["features"], held["hand"], held["arm"]),
                         str(read_attr(handle, "hand")), str(read_attr(handle, "arm")), training)
