"""The cell: scenario loading, camera placement, and a light part on black where the part is."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drakegrasp.catalog import get_example, parts
from drakegrasp.cell.camera import render_palm_camera
from drakegrasp.cell.first_image import REAL_PART_CAMERA_HEIGHT, part_pose
from drakegrasp.cell.scenario import RANDOM_XY_FRACTION, PlanarPose, Scenario
from drakegrasp.cell.station import make_station

pytestmark = pytest.mark.sim

#: Grey level (0..255) that separates the light part from the black background.
LIGHT_LEVEL = 100
#: Camera pose tolerances: position (m) and rotation-matrix entries.
CAMERA_POSITION_TOLERANCE = 1e-5
CAMERA_ROTATION_TOLERANCE = 1e-5
#: Band (pixels' footprints) around the outline where pixels may go either
#: way: pixel sampling and anti-aliasing of the edge.
EDGE_BAND_PIXELS = 1.5
#: Brightest grey level (0..255) allowed on the table away from the part, and
#: anywhere else away from it (the dark arm may enter the view).
BLACK_LEVEL = 10
DARK_LEVEL = 60
#: Depth accuracy (m) on the table top.
DEPTH_TOLERANCE = 1e-4
#: Fraction of the pixels away from the edge band that must be classified right.
MIN_AGREEMENT = 0.999
#: Small camera for the rendering tests (pixels, rad) to keep them fast.
TEST_CAMERA = dict(width=640, height=480, fov_y_deg=45.0)


def _scenario(part: str, fov_y_deg: float = TEST_CAMERA["fov_y_deg"], **kwargs) -> Scenario:
    from pydrake.systems.sensors import CameraConfig

    scenario = Scenario(part=part, **kwargs)
    scenario.palm_camera.width, scenario.palm_camera.height = TEST_CAMERA["width"], TEST_CAMERA["height"]
    scenario.palm_camera.focal = CameraConfig.FovDegrees(y=fov_y_deg)
    return scenario


def _part(name: str):
    """The catalog shape of ``name`` and its height (m)."""
    example = get_example(name)
    return example.shape, example.height


@pytest.fixture(scope="module", params=["part1", "part3", "square-1"])
def rendered(request):
    scenario = _scenario(request.param, pose=PlanarPose(0.01, -0.005, 0.4))
    station = make_station(scenario)
    return scenario, station, render_palm_camera(station)


def test_random_pose_is_reproducible_and_near_the_camera():
    a, b = part_pose(None, 11, (0.0, 0.0), 0.3), part_pose(None, 11, (0.0, 0.0), 0.3)
    assert a == b and a != part_pose(None, 12, (0.0, 0.0), 0.3)
    assert abs(a[0]) <= RANDOM_XY_FRACTION * 0.3 and abs(a[1]) <= RANDOM_XY_FRACTION * 0.3
    assert part_pose(PlanarPose(0.1, 0.2, 0.3), 11, (0.0, 0.0), 0.3) == (0.1, 0.2, 0.3)


def test_camera_looks_straight_down_from_the_requested_height(rendered):
    scenario, scene, image = rendered
    X_TC = image.X_TC
    np.testing.assert_allclose(X_TC[:3, :3], np.diag([1.0, -1.0, -1.0]), atol=CAMERA_ROTATION_TOLERANCE)
    np.testing.assert_allclose(X_TC[:3, 3], scene.cell.X_TC_first.translation(), atol=CAMERA_POSITION_TOLERANCE)
    if scenario.part in parts.PARTS:
        assert X_TC[2, 3] == pytest.approx(REAL_PART_CAMERA_HEIGHT, abs=CAMERA_POSITION_TOLERANCE)
    else:
        assert X_TC[2, 3] < 0.2
    assert image.intrinsics.width == TEST_CAMERA["width"] and image.intrinsics.height == TEST_CAMERA["height"]
    assert image.intrinsics.fy == pytest.approx(0.5 * 480 / math.tan(math.radians(22.5)))


def test_image_shows_the_light_part_on_black_where_the_part_is(rendered):
    """Back-project every pixel with the depth image into the part frame P and compare with the outline."""
    import shapely

    scenario, scene, image = rendered
    light = image.gray >= LIGHT_LEVEL
    assert 0.01 < light.mean() < 0.9
    rows, cols = np.mgrid[0:image.depth.shape[0], 0:image.depth.shape[1]]
    uv = np.column_stack([cols.ravel(), rows.ravel()]).astype(float)
    p_T = image.pixel_to_table_depth(uv)
    X_PT = scene.cell.X_TP.inverse().GetAsMatrix4()
    p_P = p_T @ X_PT[:3, :3].T + X_PT[:3, 3]
    shape, height = _part(scenario.part)
    outline = shape.polygon(1e-4)
    band = EDGE_BAND_PIXELS * image.pixel_footprint()
    # A tall part hides the table beside its far side: a ray that grazes its
    # top edge meets the table up to h r / (H - h) beyond the outline, r the
    # edge's distance from the optical axis and H the camera height.
    corners_P = np.column_stack([np.asarray(outline.exterior.coords), np.zeros(len(outline.exterior.coords))])
    corners_T = corners_P @ scene.cell.X_TP.rotation().matrix().T + scene.cell.X_TP.translation()
    r_max = np.max(np.hypot(corners_T[:, 0] - image.X_TC[0, 3], corners_T[:, 1] - image.X_TC[1, 3]))
    overhang = height * r_max / (image.X_TC[2, 3] - height)
    inside = shapely.contains_xy(outline.buffer(-band), p_P[:, 0], p_P[:, 1])
    outside = ~shapely.contains_xy(outline.buffer(band + overhang), p_P[:, 0], p_P[:, 1])
    lit = light.ravel()
    assert lit[inside].mean() >= MIN_AGREEMENT
    assert (~lit[outside]).mean() >= MIN_AGREEMENT
    # Table pixels, away from the anti-aliased silhouettes of anything else.
    import cv2

    on_table = (np.abs(p_T[:, 2]) < DEPTH_TOLERANCE).reshape(light.shape).astype(np.uint8)
    on_table = cv2.erode(on_table, np.ones((5, 5), np.uint8)).ravel().astype(bool)
    assert image.gray.ravel()[outside & on_table].max() <= BLACK_LEVEL, "the table must be black"
    assert image.gray.ravel()[outside].max() <= DARK_LEVEL, "nothing but the part may look light"


def test_depth_puts_the_table_top_at_z_zero_and_the_part_on_it(rendered):
    import shapely

    from drakegrasp.hardware import table

    scenario, scene, image = rendered
    rows, cols = np.mgrid[0:image.depth.shape[0]:7, 0:image.depth.shape[1]:7]
    uv = np.column_stack([cols.ravel(), rows.ravel()]).astype(float)
    p_T = image.pixel_to_table_depth(uv)
    on_plane = image.pixel_to_table_plane(uv)
    (cx, cy), (sx, sy) = table.TABLE_CENTER, table.TABLE_SIZE
    on_table = (np.abs(on_plane[:, 0] - cx) < 0.45 * sx) & (np.abs(on_plane[:, 1] - cy) < 0.45 * sy)
    X_PT = scene.cell.X_TP.inverse().GetAsMatrix4()
    p_P = on_plane @ X_PT[:3, :3].T + X_PT[:3, 3]
    shape, height = _part(scenario.part)
    # Rays that meet the table outside the part's outline, away from it by the part's height.
    clear = ~shapely.contains_xy(shape.polygon(1e-4).buffer(height + 0.002),
                                 p_P[:, 0], p_P[:, 1])
    table = on_table & clear
    assert table.sum() > 100
    np.testing.assert_allclose(p_T[table, 2], 0.0, atol=DEPTH_TOLERANCE)
    p_P_seen = p_T @ X_PT[:3, :3].T + X_PT[:3, 3]
    over_part = shapely.contains_xy(shape.polygon(1e-4), p_P_seen[:, 0], p_P_seen[:, 1])
    on_part = over_part & np.isfinite(p_T[:, 2]) & (p_T[:, 2] > DEPTH_TOLERANCE)
    assert on_part.any() and p_T[on_part, 2].max() <= height + DEPTH_TOLERANCE


def test_small_example_fills_the_image():
    image = render_palm_camera(make_station(_scenario("square-2", seed=3)))
    assert 0.05 < (image.gray >= LIGHT_LEVEL).mean() < 0.6
    assert image.pixel_footprint() < 0.2e-3


def test_out_of_reach_automatic_height_rises_and_a_chosen_one_is_refused():
    from drakegrasp.errors import DrakeGraspError
    from drakegrasp.cell.station import FALLBACK_CAMERA_HEIGHTS

    # bench-1m under a 30 degree camera would fill the image from 0.71 m, where the arm cannot
    # look straight down (its elbow and wrist limits).
    station = make_station(_scenario("bench-1m", fov_y_deg=30.0, seed=1))
    assert station.cell.X_TC_first.translation()[2] == pytest.approx(FALLBACK_CAMERA_HEIGHTS[0])
    with pytest.raises(DrakeGraspError, match="joint limits"):
        make_station(_scenario("bench-1m", camera_height=0.8))
    with pytest.raises(DrakeGraspError, match="below the lowest"):
        make_station(_scenario("part3", camera_height=0.05))


def test_unknown_part_and_bad_fingertip_are_refused():
    from drakegrasp.errors import InvalidParameterError

    with pytest.raises(InvalidParameterError, match="no-such-part"):
        make_station(_scenario("no-such-part"))
    with pytest.raises(InvalidParameterError, match="knurled"):
        make_station(_scenario("part1", fingertip="knurled"))


def test_plane_mappings_agree_and_first_view_reports_the_pose(rendered):
    import json

    from drakegrasp.cell.camera import FirstView

    scenario, scene, image = rendered
    uv = np.array([[10.0, 20.0], [320.0, 240.0], [600.0, 400.0]])
    z = scene.cell.part_height
    fx, fy, cx, cy, distance = image.plane_scale(z)
    p_C = np.column_stack([(uv[:, 0] - cx) * distance / fx, (uv[:, 1] - cy) * distance / fy])
    # Equal up to the IK tolerance on the camera looking straight down.
    np.testing.assert_allclose(image.plane_to_table(p_C, z), image.pixel_to_table_plane(uv, z), atol=1e-5)
    view = FirstView(image, scenario.part, scene.cell.fingertip, scene.cell.finger_radius,
                     scene.cell.planner_finger_radius, z, scene.cell.X_TP.GetAsMatrix4())
    assert json.loads(json.dumps(view.to_dict()))["X_TP"][0][3] == pytest.approx(0.01)


#: Border pixels back-projected with the nearest surface lie this close (in
#: pixel footprints at the part's top) to the outline in x and y: 99 % of them,
#: and the median. Border pixels are mask pixels, whose centres lie about half
#: a pixel inside the edge.
BORDER_TOLERANCE_PIXELS = 2.0
BORDER_MEDIAN_PIXELS = 1.0
#: Largest median signed distance (pixel footprints): the border is not biased.
BORDER_BIAS_PIXELS = 0.5


def test_mask_border_back_projects_onto_the_outline(rendered):
    import cv2
    import shapely

    scenario, scene, image = rendered
    mask = (image.gray >= LIGHT_LEVEL).astype(np.uint8)
    contours, _ = cv2.findContours(mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    uv = np.concatenate([c.reshape(-1, 2) for c in contours]).astype(float)
    p_T = image.pixel_to_table_nearest_surface(uv)
    X_PT = scene.cell.X_TP.inverse().GetAsMatrix4()
    p_P = p_T @ X_PT[:3, :3].T + X_PT[:3, 3]
    shape, height = _part(scenario.part)
    outline = shape.polygon(1e-4)
    distance = shapely.distance(outline.boundary, shapely.points(p_P[:, 0], p_P[:, 1]))
    footprint = image.pixel_footprint(height)
    assert np.quantile(distance, 0.99) < BORDER_TOLERANCE_PIXELS * footprint
    assert np.median(distance) < BORDER_MEDIAN_PIXELS * footprint
    signed = np.where(shapely.contains_xy(outline, p_P[:, 0], p_P[:, 1]), -distance, distance)
    assert abs(np.median(signed)) < BORDER_BIAS_PIXELS * footprint, "the border is biased in or out"


def test_the_whole_images_heights_are_the_back_projected_pixels_heights(rendered):
    """``table_heights`` (every pixel at once, as execution reads heights) gives the z of
    ``pixel_to_table_depth`` (the readable one, pixel by pixel), and NaN where that has no depth."""
    _, _, image = rendered
    heights = image.table_heights()
    rows, cols = np.mgrid[0:image.depth.shape[0], 0:image.depth.shape[1]]
    z = image.pixel_to_table_depth(np.column_stack([cols.ravel(), rows.ravel()]).astype(float))[:, 2]
    z = z.reshape(heights.shape)
    assert np.array_equal(np.isnan(heights), np.isnan(z))
    assert np.nanmax(np.abs(heights - z)) <= 1e-12
    assert np.nanmax(heights) > 1e-3  # the part's top is in view
