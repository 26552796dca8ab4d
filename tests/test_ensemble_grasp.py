"""Paper 1's hand and arm MNNs: inputs, held-out objects, predictions through the bases and the coupling, the file."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
from _mnn_data import synthetic_robot_grasps

from synergrasp.ensemble import (HandCoupling, evaluate_grasp_networks, grasp_features, grasp_type_bit,
                                 held_out_objects, predict_grasp, spec_features, train_grasp_networks)
from synergrasp.ensemble.files import read_mnn, write_mnn
from synergrasp.errors import FileFormatError, NotFoundError
from synergrasp.robots import load_robot


@pytest.fixture(scope="module")
def grasps():
    return synthetic_robot_grasps()


@pytest.fixture(scope="module")
def networks(grasps):
    return train_grasp_networks(grasps, HandCoupling.from_robot(load_robot("schunk_svh")), n_networks=4)


def test_inputs_follow_the_paper():
    np.testing.assert_allclose(spec_features("sphere:diameter=0.06", "precision"), [0.06, 0.06, 0.0, 1.0])
    np.testing.assert_allclose(spec_features("cylinder:diameter=0.05,height=0.2", "power"), [0.05, 0.2, 0.0, 0.0])
    np.testing.assert_allclose(spec_features("box:length=0.1,width=0.03,height=0.07", "lateral"), [0.03, 0.07, 0.1, 1])
    assert grasp_type_bit("box", "power") == 0
    with pytest.raises(NotFoundError, match="unknown grasp type for a sphere 'lateral'; available: power, precision"):
        grasp_type_bit("sphere", "lateral")


def test_held_out_objects_are_whole_interior_objects(grasps):
    features = grasp_features(grasps)
    specs, families = grasps.columns["object_spec"], grasps.columns["object_family"]
    held = held_out_objects(specs, families, features, 0.2, seed=0)
    for family, n_objects in (("sphere", 11), ("cylinder", 11), ("box", 6)):
        chosen = [s for s in held if s.startswith(family)]
        assert len(chosen) == round(0.2 * n_objects)
        sizes = sorted({features[i, 2 if family == "box" else 0] for i, s in enumerate(specs) if s.startswith(family)})
        for spec in chosen:
            size = features[specs.index(spec), 2 if family == "box" else 0]
            assert sizes[0] < size < sizes[-1]


def test_training_never_sees_the_held_out_objects(grasps, networks):
    held = set(networks.held_out.object_spec)
    rows = [i for i, s in enumerate(grasps.columns["object_spec"]) if s in held]
    assert len(rows) == len(networks.held_out.features) and len(rows) > len(held)  # both grasps of each object
    assert networks.hand.division_.shape[1] == len(grasps) - len(rows)
    np.testing.assert_allclose(networks.held_out.hand, grasps.columns["hand_synergies"][rows])


def test_prediction_goes_through_the_synergies_and_the_coupling(networks):
    model = load_robot("schunk_svh")
    prediction = predict_grasp(networks, "cylinder:diameter=0.05,height=0.2", "power")
    features = spec_features("cylinder:diameter=0.05,height=0.2", "power")[None]
    np.testing.assert_allclose(prediction.hand_synergies, networks.hand.predict(features)[0])
    motors = np.clip(networks.hand_synergies.inverse_transform(prediction.hand_synergies),
                     networks.coupling.motor_lower, networks.coupling.motor_upper)
    actuated = np.zeros(model.na)
    actuated[[model.actuated_names.index(model.mj_model.joint(int(model.mj_model.actuator_trnid[a, 0])).name)
              for a in range(model.mj_model.nu)]] = motors
    np.testing.assert_allclose(prediction.joints, model.joints_from_actuated(actuated), atol=1e-12)
    assert model.within_limits(prediction.joints[None])[0]
    position, quaternion = networks.arm_synergies.inverse_transform(networks.arm.predict(features))
    np.testing.assert_allclose(prediction.palm_position, position[0])
    np.testing.assert_allclose(prediction.palm_quaternion, quaternion[0])
    assert np.isclose(np.linalg.norm(prediction.palm_quaternion), 1.0)


def test_model_file_round_trip_and_errors(networks, tmp_path):
    path = tmp_path / "mnn.h5"
    write_mnn(path, networks)
    loaded = read_mnn(path)
    # what the file stores comes back to the bit, in C order (so derived values take the same BLAS path)
    for part in ("hand", "arm", "hand_synergies", "arm_synergies"):
        stored, read = getattr(networks, part).to_arrays(), getattr(loaded, part).to_arrays()
        assert stored.keys() == read.keys()
        for name in stored:
            np.testing.assert_array_equal(stored[name], read[name], err_msg=f"{part}.{name}")
    assert networks.hand_synergies.components_.flags.c_contiguous
    assert networks.arm_synergies.position_components_.flags.c_contiguous
    # derived values: products of the same arrays, equal up to the rounding of a BLAS kernel (1e-12 absolute)
    a = predict_grasp(networks, "sphere:diameter=0.05", "precision")
    b = predict_grasp(loaded, "sphere:diameter=0.05", "precision")
    for field in ("hand_synergies", "joints", "palm_position", "palm_quaternion"):
        np.testing.assert_allclose(getattr(a, field), getattr(b, field), rtol=0, atol=1e-12, err_msg=field)
    original, reloaded = evaluate_grasp_networks(networks), evaluate_grasp_networks(loaded)
    np.testing.assert_allclose(original.mse_individual_arm, reloaded.mse_individual_arm, rtol=1e-12)
    with h5py.File(path, "a") as handle:
        del handle["hand_coupling/offset"]
    with pytest.raises(FileFormatError, match="mnn.h5: invalid synergrasp.mnn file: missing 'offset'"):
        read_mnn(path)
