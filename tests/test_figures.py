"""Figures: units on every axis, stop counts, a zoom on the collisions, a fitted colour range."""

import matplotlib.pyplot as plt
import numpy as np
import pytest

from srnn_drake import figures
from srnn_drake.core.geometry import Obstacle
from srnn_drake.core.metrics import SegmentRecord

VIA = np.array([[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]])
OBSTACLES = [Obstacle(center=[0.0, -0.6], radius=0.2)]


def _records(stop_times):
    """Segments of 0.8 s; a stop (at the same place) in the segments holding stop_times."""
    records = []
    for i in range(20):
        start = 0.8 * i
        path = np.linspace([-0.6, -0.6], [0.6, -0.6], 17)
        alpha = np.zeros(16)
        stop = [t for t in stop_times if start <= t < start + 0.8]
        if stop:
            alpha[8:] = 0.1
        records.append(SegmentRecord(index=i, start_time=start, plan=path, executed=path,
                                     alpha=alpha, active_via=1,
                                     stop_step=8 if stop else None,
                                     stop_time=stop[0] if stop else None))
    return records


def test_stops_at_one_place_are_one_marker_with_their_count():
    centres, counts = figures.group_points(
        np.array([[0.0, -0.4], [0.01, -0.4], [0.5, 0.5]]), radius=0.03)
    assert counts.tolist() == [2, 1]
    np.testing.assert_allclose(centres[0], [0.005, -0.4])
    fig, ax = plt.subplots()
    figures.draw_stops(ax, np.array([[0.0, -0.4], [0.01, -0.4], [0.5, 0.5]]))
    assert [t.get_text() for t in ax.texts] == ["2"]  # only the shared place is labelled
    plt.close(fig)


def test_workspace_axes_say_what_a_unit_is():
    fig, ax = plt.subplots()
    figures.draw_workspace(ax, VIA, OBSTACLES, metres_per_unit=0.3)
    assert "1 unit = 0.30 m" in ax.get_xlabel() and "1 unit = 0.30 m" in ax.get_ylabel()
    plt.close(fig)


def test_dissonance_zooms_on_collisions_seconds_apart():
    fig = figures.dissonance_figure(_records([4.1, 6.5]), 0.03, 0.05, "t", "units, L2")
    overview, zoom = fig.axes
    assert zoom.get_xlim() == pytest.approx((4.1 - 2.0, 6.5 + 3.0))
    assert "2 stop(s)" in zoom.get_title()
    for ax in fig.axes:
        assert ax.get_xlabel() == "time (s)" and ax.get_ylabel() == "alpha_t (units, L2)"
    plt.close(fig)
    fig = figures.dissonance_figure(_records([]), 0.03, 0.05, "t")
    assert len(fig.axes) == 1  # nothing to zoom on
    plt.close(fig)


def test_weight_map_fits_its_colours_and_shows_via_points():
    change = np.zeros(9)
    change[4] = -0.6  # only inhibition, as after an obstacle
    change[0] = 0.05
    fig, ax = plt.subplots()
    figures.draw_weight_change(ax, change, 3, OBSTACLES, via_points=VIA)
    norm = ax.images[0].norm
    assert (norm.vmin, norm.vmax) == pytest.approx((-0.6, 0.05))  # not (-0.6, 0.6)
    assert norm(0.0) == pytest.approx(0.5)  # zero stays white
    assert any(line.get_label() == "via points" for line in ax.lines)
    assert "unit" in ax.get_xlabel()
    plt.close(fig)
    fig, ax = plt.subplots()
    figures.draw_weight_change(ax, -np.abs(change), 3, OBSTACLES)  # losses only
    image = ax.images[0]
    assert (image.norm.vmin, image.norm.vmax) == pytest.approx((-0.6, 0.0))
    white = np.asarray(image.cmap(image.norm(0.0))[:3])
    assert white.min() > 0.9  # zero is white, the whole scale is blue
    plt.close(fig)


def test_every_run_figure_is_written(tmp_path):
    records = _records([4.1, 4.3])
    figures.plot_paths(tmp_path / "p.png", records, VIA, OBSTACLES, "t")
    figures.plot_dissonance(tmp_path / "d.png", records, 0.03, 0.05, "t")
    figures.plot_weight_change(tmp_path / "w.png", np.linspace(-1, 0, 9), 3, OBSTACLES, "t",
                               via_points=VIA)
    for name in ("p.png", "d.png", "w.png"):
        assert (tmp_path / name).stat().st_size > 10_000


def test_three_stops_at_one_place_are_one_disc_with_the_count_inside():
    # Chained near misses: the second is near both others, the first and third are not.
    stops = np.array([[0.0, -0.4], [0.025, -0.4], [0.05, -0.4]])
    centres, counts = figures.group_points(stops, radius=0.03)
    assert counts.tolist() == [3]
    fig, ax = plt.subplots()
    figures.draw_stops(ax, stops)
    assert [t.get_text() for t in ax.texts] == ["3"]
    text = ax.texts[0]
    assert text.get_position() == pytest.approx(tuple(centres[0]))  # inside the disc
    assert (text.get_ha(), text.get_va()) == ("center", "center")
    assert [line.get_marker() for line in ax.lines] == ["o"]  # no cross beside a number
    plt.close(fig)


def test_weight_change_colour_bar_labels_both_halves():
    change = np.zeros(9)
    change[4], change[0] = -0.6, 0.05  # a large loss, a small gain
    fig, ax = plt.subplots()
    figures.draw_weight_change(ax, change, 3, OBSTACLES)
    bar = fig.axes[-1]
    ticks = np.asarray(bar.get_yticks())
    labels = [t.get_text() for t in bar.get_yticklabels()]
    assert (ticks > 0).any() and (ticks < 0).any() and 0.0 in ticks
    assert all(labels) and "0.05" in labels and "-0.6" in labels
    plt.close(fig)


def test_dissonance_cap_is_drawn_and_named():
    fig = figures.dissonance_figure(_records([4.1]), 0.03, 0.05, "t", cap=0.2)
    for ax in fig.axes:
        caps = [line for line in ax.lines if "cap" in line.get_label()]
        assert len(caps) == 1 and caps[0].get_ydata()[0] == pytest.approx(0.2)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any("alpha_max 0.2" in label and "clipped" in label for label in labels)
    plt.close(fig)


def test_a_3d_runs_figures_include_the_map_along_each_axis(tmp_path):
    """A short e1_3d run (kinematic) writes the three projections; the x-z panel shows the
    sphere's depth (z = 0.3), which the x-y projection cannot."""
    from pathlib import Path

    from srnn_drake.backends.kinematic import run_kinematic
    from srnn_drake.run_folder import write_run_folder
    from srnn_drake.scenario import load_scenario

    scenarios = Path(__file__).resolve().parents[1] / "diagrams" / "online_adaptation.yaml"
    scenario = load_scenario(filename=str(scenarios), scenario_name="e1_3d")
    scenario.simulation_duration = 12.0
    result = run_kinematic(scenario)
    assert result.summary["learning_segments"] >= 1
    folder = write_run_folder(result, tmp_path / "run")
    for name in ("paths", "weight_change", "weight_change_projections"):
        assert (folder / "figures" / f"{name}.png").stat().st_size > 10_000
    fig = figures.weight_change_projections_figure(
        result.incoming_change, result.srnn.grid.dims, scenario.obstacles, "t",
        np.array(scenario.via_points))
    (xy, xz, yz) = (ax.images[0] for ax in fig.axes[:3])
    assert xy.get_array().shape == (15, 15) and xz.get_array().shape == (8, 15)
    assert yz.get_array().shape == (8, 15)

    def deepest(image):  # (horizontal, vertical) coordinates of the most negative pixel
        field = np.asarray(image.get_array())
        row, col = np.unravel_index(np.argmin(field), field.shape)
        left, right, bottom, top = image.get_extent()
        return (left + (col + 0.5) * (right - left) / field.shape[1],
                bottom + (row + 0.5) * (top - bottom) / field.shape[0])

    sphere = np.array(scenario.obstacles[0].center)
    spacing = 2 / 14
    # The learned loss lies at the sphere in every projection, each in its own coordinates.
    assert np.allclose(deepest(xy), sphere[[0, 1]], atol=2.5 * spacing)
    assert np.allclose(deepest(xz), sphere[[0, 2]], atol=2.5 * spacing)
    assert np.allclose(deepest(yz), sphere[[1, 2]], atol=2.5 * spacing)
    # The x-z panel is not the x-y map relabelled: its vertical axis is the depth.
    assert xz.get_extent()[2:] == pytest.approx((-0.5 - spacing / 2, 0.5 + spacing / 2))
    assert abs(deepest(xz)[1] - deepest(xy)[1]) > spacing
    plt.close(fig)
