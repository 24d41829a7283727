"""The palm camera's windowed supersampling: the same image as supersampling the whole view."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.sim

#: Fraction of the window's pixels that may differ from the whole-view render: the window's
#: camera has the same rays, but the renderer rounds its projection differently, which moves a
#: few samples exactly on an edge to the other side (part1: 115 of 470,000 pixels).
MAX_DIFFERING_FRACTION = 1e-3


def test_the_window_is_the_bounding_box_of_non_uniform_pixels_with_margin_and_principal_point():
    from drakegrasp.cell.station_systems import supersampling_window

    image = np.zeros((48, 64, 4), dtype=np.uint8)
    assert supersampling_window(image, (31.5, 23.5)) is None
    image[10:20, 5:9, 1] = 7
    assert supersampling_window(image, (31.5, 23.5), margin=2) == (2, 7, 32, 24)
    assert supersampling_window(image, (6.5, 12.5), margin=2) == (2, 7, 12, 23)
    assert supersampling_window(image[:, :, :3].copy(), (6.5, 12.5), margin=0) == (4, 9, 10, 21)
    image[0, 63, 3] = 1  # a corner pixel alone, and the window clipped to the image
    assert supersampling_window(image, (6.5, 12.5), margin=2) == (2, 0, 64, 23)


def test_windowed_supersampling_matches_the_whole_view_and_outside_the_window_the_single_samples(
        make_cached_station):
    from drakegrasp.cell.camera import render_palm_camera
    from drakegrasp.cell.scenario_loading import load_scenario

    station = make_cached_station(load_scenario(scenario_name="square-1-small-camera"))
    context = station.CreateDefaultContext()
    station.hold_defaults(context)
    image = render_palm_camera(station, context).color
    system = station.GetSubsystemByName("palm_camera.supersampling")
    sub = system.GetMyContextFromRoot(context)
    samples = system.get_input_port(0).Eval(sub).data
    h, w = samples.shape[:2]
    whole = system.render(system.GetInputPort("query_object").Eval(sub), (0, 0, w, h))[:, :, :3]
    u0, v0, u1, v1 = system.window(samples)
    assert 0 < (u1 - u0) * (v1 - v0) < 0.9 * w * h  # a window, not the whole image
    outside = np.ones((h, w), dtype=bool)
    outside[v0:v1, u0:u1] = False
    np.testing.assert_array_equal(image[outside], whole[outside])
    np.testing.assert_array_equal(image[outside], samples[outside][:, :3])
    differ = np.any(image != whole, axis=2)
    assert differ.sum() <= MAX_DIFFERING_FRACTION * (u1 - u0) * (v1 - v0)
    assert (image != samples[:, :, :3]).any()  # the supersampled pixels are not the single samples


def test_the_scene_bench_compares_the_windowed_and_the_whole_view_plans():
    """square-1 at its default pose (k = 3, windowed and whole): the same edge structure and
    best grasp, points within a hundredth of a pixel's footprint."""
    from drakegrasp.benchmarks.scene import compare_scene, summary_lines

    case = compare_scene("square-1")
    assert case["supersampling"] == 3 and case["reference_supersampling"] == 3
    assert 0 < case["window_fraction"] < 0.9
    assert case["models"]["same_structure"] and case["same_best"]
    assert case["best_relative_difference"]["windowed_best_in_whole"] == pytest.approx(1.0, abs=1e-6)
    assert case["models"]["max_difference"]["points_m"] < 0.01 * case["pixel_footprint_m"]
    lines = summary_lines({"process": None, "cases": [case]})
    assert len(lines) == 1 and "square-1" in lines[0]


def test_a_knife_edge_grasp_can_flip_with_a_few_pixels():
    """The tests' small camera (k = 2): two pixels differ and the edge models agree within
    1 um, but one grasp on the edge of Ceva's tolerance fails step 4 in the windowed image, and
    it is the one of largest area, which normalizes Q_g: the best grasp differs (README, Known
    limits). The plans otherwise agree."""
    from drakegrasp.benchmarks.scene import compare_scene

    case = compare_scene("square-1-small-camera")
    assert case["supersampling"] == 2 and case["reference_supersampling"] == 2
    assert case["pixels_differing"] <= 10 and case["models"]["same_structure"]
    assert case["models"]["max_difference"]["points_m"] < 1e-6
    assert case["n_potential"]["windowed"] == case["n_potential"]["whole"]
    assert abs(case["n_immobilizing"]["windowed"] - case["n_immobilizing"]["whole"]) <= 1
