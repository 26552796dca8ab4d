"""Paper 2's figures: each writes a PNG of the size asked for; the drawn data are the model's; the graspable-space
projection is the exact marginal of the mixture."""

from __future__ import annotations

import matplotlib.image
import numpy as np
import pytest
from scipy.integrate import trapezoid

from synergrasp.graspable import SynergyGraspModel
from synergrasp.graspable.features import POSITION_COLUMNS
from synergrasp.graspable import initial_poses
from synergrasp.graspable.projection import position_marginal_log_likelihood, position_projection
from synergrasp.graspable.synthesis_run import object_center, palm_frame, synthesize_grasps
from synergrasp.graspable.space import GraspableSpace
from synergrasp.graspable.synthesis import AscentOptions, SynthesisOptions
from synergrasp.graspable.toy import toy_grasp_set
from synergrasp.objects import get_object
from synergrasp.report import figures
from synergrasp.robots import load_robot
from synergrasp.synergy import SynergyBasis

OBJECT = "cylinder:diameter=0.08,height=0.24"


@pytest.fixture(scope="module")
def fitted():
    hand = load_robot("barrett")
    position, rotation, joints = toy_grasp_set(240, n_joints=hand.nj, random_state=2)
    joints = np.clip(joints, hand.joint_lower, hand.joint_upper)
    model = SynergyGraspModel(space=GraspableSpace(component_range=(1, 4))).fit(position, rotation, joints)
    return hand, get_object(OBJECT), model, position


def png_size(path) -> tuple[int, int]:
    height, width = matplotlib.image.imread(path).shape[:2]
    return width, height


def test_bic_figure_draws_the_models_curves_and_marks_its_choice(fitted, tmp_path):
    _, _, model, _ = fitted
    space = model.space_
    figure = figures.bic_figure(space, figsize=(6.0, 3.0))
    standard_axes, paper_axes = figure.axes
    for ax, values in ((standard_axes, space.bic_standard_), (paper_axes, space.bic_paper_)):
        curve = ax.lines[0]
        np.testing.assert_array_equal(curve.get_xdata(), space.bic_n_components_)
        np.testing.assert_array_equal(curve.get_ydata(), values)
    chosen = [line for line in standard_axes.lines if line.get_marker() == "*"]
    assert len(chosen) == 1 and chosen[0].get_xdata()[0] == space.n_components_
    assert space.bic_standard_[space.bic_n_components_ == space.n_components_][0] == space.bic_standard_.min()
    assert png_size(figures.save_figure(figure, tmp_path / "bic.png", dpi=50)) == (300, 150)


def test_synergy_postures_are_the_mean_plus_lambda_times_each_synergy(fitted):
    _, _, model, _ = fitted
    basis: SynergyBasis = model.synergies_
    postures = figures.synergy_joints(basis, (-1.0, 0.0, 0.5), n_synergies=3)
    assert postures.shape == (3, 3, basis.n_joints_)
    # Back in synergy space, posture (j, lambda) has coefficient lambda on synergy j and 0 elsewhere.
    coefficients = basis.transform(postures.reshape(-1, basis.n_joints_)).reshape(3, 3, 3)
    expected = np.einsum("jk,l->jlk", np.eye(3), [-1.0, 0.0, 0.5])
    np.testing.assert_allclose(coefficients, expected, atol=1e-12)


def test_position_projection_is_the_marginal_of_the_position_likelihood(fitted):
    _, _, model, training = fitted
    projection = position_projection(model, ("x", "z"), resolution=9, training_position=training)
    space = model.space_
    scale_y = space.feature_scale_[POSITION_COLUMNS][1]
    # Integrate the 3-D position likelihood over y numerically (model coordinates: dy_model = dy / scale_y).
    y = np.linspace(-1.5, 1.5, 6001)
    for row, col in ((2, 3), (4, 4), (6, 1)):
        u, v = projection.u[col], projection.v[row]
        points = np.column_stack([np.full_like(y, u), y, np.full_like(y, v)])
        integral = trapezoid(np.exp(model.position_log_likelihood(points)), y) / scale_y
        assert projection.log_likelihood[row, col] == pytest.approx(np.log(integral), abs=1e-6)
    # The level leaves the threshold quantile (1 %) of the training positions below it.
    marginal = position_marginal_log_likelihood(model, ("x", "z"), training[:, [0, 2]])
    assert np.count_nonzero(marginal < projection.level) == int(np.floor(0.01 * len(training)))
    np.testing.assert_allclose(projection.centers, model.component_positions()[:, [0, 2]])


def test_plot_figures_write_pngs_of_the_requested_size(fitted, tmp_path):
    hand, obj, model, training = fitted
    surface = obj.sample_surface(300, seed=0).points
    projection = position_projection(model, ("x", "z"), resolution=40, training_position=training)
    approach, palm = palm_frame(hand)
    start_position, start_rotation = initial_poses(6, approach, palm, center=object_center(obj), random_state=0)
    result = model.synthesize(start_position, start_rotation, center=object_center(obj),
                              options=SynthesisOptions(AscentOptions(max_iterations=40)), record_path=True)
    drawn = {
        "fig4a": figures.grasp_positions_figure(training, surface, figsize=(4.0, 4.0)),
        "fig4b": figures.graspable_space_figure(projection, surface, figsize=(4.0, 3.0)),
        "fig6": figures.synthesis_paths_figure(projection, result.path_position, result.reached, surface,
                                               figsize=(4.0, 3.0)),
    }
    sizes = {"fig4a": (200, 200), "fig4b": (200, 150), "fig6": (200, 150)}
    for name, figure in drawn.items():
        assert png_size(figures.save_figure(figure, tmp_path / f"{name}.png", dpi=50)) == sizes[name]
    # Fig. 6 draws each trial's path through the stored positions, start to end.
    lines = [line for line in drawn["fig6"].axes[0].lines if len(line.get_xdata()) > 1]
    np.testing.assert_allclose(lines[0].get_xydata(), result.path_position[0][:, [0, 2]])
    assert list(tmp_path.glob(".*")) == []


def test_render_figures_write_pngs(fitted, tmp_path):
    hand, obj, model, _ = fitted
    figure = figures.synergy_figure(hand, model.synergies_, lambdas=(-1.0, 1.0), n_synergies=1,
                                    image_size=(64, 48))
    assert len(figure.axes) == 2
    path = figures.save_figure(figure, tmp_path / "fig2.png", dpi=40)
    width, height = figure.get_size_inches() * 40
    assert png_size(path) == (round(width), round(height))

    run = synthesize_grasps(model, hand, obj, hand_name="barrett", object_name=OBJECT, n_trials=2,
                            options=SynthesisOptions(AscentOptions(max_iterations=20)))
    grid = figures.grasp_grid_figure(hand, obj, run.grasps, [0, 1], columns=2, initial=True, image_size=(64, 48))
    assert len(grid.axes) == 4
    assert png_size(figures.save_figure(grid, tmp_path / "grid.png", dpi=40))[0] == round(
        grid.get_size_inches()[0] * 40)
