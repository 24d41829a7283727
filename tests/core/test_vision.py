"""Vision against analytic ground truth: rendered examples, curvature signs, frames, depth input."""

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, strategies as st

from core_support import example_model
from drakegrasp.config import PlannerParams, VisionParams
from drakegrasp.geometry.edges import HOLE
from drakegrasp.errors import ImageError, InvalidParameterError
from drakegrasp.catalog import get_example
from drakegrasp.planning import plan
from drakegrasp.geometry.shapes import Shape, circle_loop, polygon_loop
from drakegrasp.vision import ImageScale, edge_model_from_image
from drakegrasp.vision.edges_from_mask import split_segments
from drakegrasp.vision.render import render_shape

MM = 1e-3


def image_model(name):
    ex = get_example(name)
    img = render_shape(ex.shape, ex.render_pixel_size)
    return ex, img, edge_model_from_image(img.image, img.scale, VisionParams(spacing=ex.spacing))


def kinds(model):
    return sorted((seg.kind, seg.edge_kind) for seg in model.segments)


@pytest.mark.parametrize("name", ["triangle", "square-1", "square-2", "square-3", "square-plain", "disc",
                                  "plate-holes"])
def test_rendered_examples_have_the_analytic_segments(name):
    ex, _, from_image = image_model(name)
    _, analytic, params = example_model(name)
    assert kinds(from_image) == kinds(analytic)
    assert len(from_image.edges) == len(analytic.edges)


@pytest.mark.parametrize("name, ratio_tol, metric_rtol, best_rtol", [
    # every side and arc between two corners carries the analytic count of points, placed from
    # the same vertex: n_potential is the outline's (measured: equal); the largest lambda_mean and
    # area agree within 6 % (measured: 5.5 % at most, plate-holes' lambda_mean: the settled step 4
    # reads each contact's sub-pixel place and normal); the optimum's lambda_mean within 15 %
    # (measured: 13 %, square-2, where the robust choice takes one of two near-equal grasps)
    ("triangle", 0.005, 0.06, 0.15), ("square-1", 0.005, 0.06, 0.15), ("square-2", 0.005, 0.06, 0.15),
    ("square-3", 0.005, 0.06, 0.15), ("plate-holes", 0.005, 0.06, 0.15),
    # measured: n_potential 1.011 of the outline's, best lambda_mean and area within 7 % (a
    # near-equal optimum; the largest lambda_mean and area within 1.2 %)
    ("bench-1m", 0.02, 0.08, 0.08)])
def test_planning_from_a_rendered_image_matches_the_analytic_plan(name, ratio_tol, metric_rtol, best_rtol):
    ex, img, from_image = image_model(name)
    _, analytic, params = example_model(name)
    a, i = plan(analytic, params), plan(from_image, params)
    assert i.n_potential / a.n_potential == pytest.approx(1.0, abs=ratio_tol)
    assert a.best is not None and i.best is not None
    for metric in ("lambda_mean", "area"):
        assert getattr(i.immobilizing, metric).max() == pytest.approx(getattr(a.immobilizing, metric).max(),
                                                                       rel=metric_rtol)
    assert i.best.lambda_mean == pytest.approx(a.best.lambda_mean, rel=best_rtol)
    # the image plan's contacts lie on the true outline, within half a pixel
    truth = shapely.affinity.affine_transform(ex.shape.polygon(), [1, 0, 0, -1, *img.p_CP])
    for f in i.best.fingers:
        assert truth.boundary.distance(shapely.Point(f.contact)) < 0.5 * ex.render_pixel_size


def test_negative_controls_stay_negative_from_images():
    for name in ("square-plain", "disc"):
        _, _, model = image_model(name)
        _, _, params = example_model(name)
        assert plan(model, params).n_immobilizing == 0


def test_curvature_sign_on_perimeter_and_holes():
    _, _, model = image_model("plate-holes")
    outside = model.edges[0]
    holes = [e for e in model.edges if e.kind == HOLE]
    assert len(holes) == 3
    for hole in holes:  # a circular hole is concave all round, seen from the material
        assert (hole.curvature > 0).mean() > 0.95
    radius6 = max(holes, key=lambda e: len(e.points))
    assert np.median(radius6.curvature) == pytest.approx(1 / (6 * MM), rel=0.1)
    _, _, disc = image_model("disc")
    assert (disc.edges[0].curvature < 0).mean() > 0.95
    assert np.median(disc.edges[0].curvature) == pytest.approx(-1 / (10 * MM), rel=0.1)
    assert outside.kind == "outside"


def test_camera_frame_convention_and_handedness():
    """p_C = ((u - cx) px, (v - cy) px); a part rendered off-centre lands where it was drawn."""
    shape = Shape("L", polygon_loop([(0, 0), (30 * MM, 0), (30 * MM, 10 * MM), (10 * MM, 10 * MM),
                                     (10 * MM, 25 * MM), (0, 25 * MM)]))
    px = 0.1 * MM
    img = render_shape(shape, px, margin=5 * MM)
    model = edge_model_from_image(img.image, ImageScale.from_pixel_size(px), VisionParams(spacing=1 * MM))
    expected = shapely.affinity.affine_transform(shape.polygon(), [1, 0, 0, -1, *img.p_CP])
    assert model.material.symmetric_difference(expected).area < 0.02 * expected.area
    # the L's inside corner is concave: one short concave run or none, never convex material there
    assert model.n_concave <= 1 and model.n_non_concave == 6
    # mirrored image: still material on the left, still the same segment kinds
    mirrored = edge_model_from_image(img.image[:, ::-1].copy(), ImageScale.from_pixel_size(px),
                                     VisionParams(spacing=1 * MM))
    assert kinds(mirrored) == kinds(model)


def test_intrinsics_and_camera_height_give_the_pixel_footprint():
    ex, img, by_size = image_model("square-1")
    h, w = img.image.shape
    z = 0.5
    f = z / ex.render_pixel_size
    scale = ImageScale.from_intrinsics(f, f, (w - 1) / 2, (h - 1) / 2, camera_height=z)
    by_intrinsics = edge_model_from_image(img.image, scale, VisionParams(spacing=ex.spacing))
    np.testing.assert_allclose(by_intrinsics.edges[0].points, by_size.edges[0].points, atol=1e-12)


def test_depth_image_gives_the_same_edges_as_the_grey_image():
    ex, img, grey = image_model("plate-holes")
    camera_height = 0.3
    depth = np.where(img.image > 100, camera_height - 1.5 * MM, camera_height)
    model = edge_model_from_image(depth, img.scale, VisionParams(spacing=ex.spacing), depth=True)
    assert kinds(model) == kinds(grey)
    assert abs(model.material.area - grey.material.area) < 0.01 * grey.material.area


def test_images_without_a_part_are_errors_naming_the_problem():
    with pytest.raises(ImageError, match="single grey level"):
        edge_model_from_image(np.zeros((50, 50), np.uint8), ImageScale.from_pixel_size(1e-3))
    with pytest.raises(ImageError, match="too small"):
        edge_model_from_image(np.zeros((1, 1), np.uint8), ImageScale.from_pixel_size(1e-3))
    touching = np.zeros((50, 50), np.uint8)
    touching[:, :20] = 200
    with pytest.raises(ImageError, match="border"):
        edge_model_from_image(touching, ImageScale.from_pixel_size(1e-3))
    speck = np.zeros((50, 50), np.uint8)
    speck[25, 25] = 255
    with pytest.raises(ImageError, match="no part"):
        edge_model_from_image(speck, ImageScale.from_pixel_size(1e-3))


@given(w=st.floats(8, 40), h=st.floats(8, 30), hole_r=st.floats(0.3, 3.5), noise=st.floats(0, 15),
       angle=st.floats(0, math.pi))
def test_random_rendered_parts_never_crash(w, h, hole_r, noise, angle):
    c, s = math.cos(angle), math.sin(angle)
    corners = [(x * c - y * s, x * s + y * c) for x, y in [(0, 0), (w, 0), (w, h), (0, h)]]
    centre = ((w * c - h * s) / 2, (w * s + h * c) / 2)
    shape = Shape("r", polygon_loop([(x * MM, y * MM) for x, y in corners]),
                  (circle_loop((centre[0] * MM, centre[1] * MM), hole_r * MM),))
    img = render_shape(shape, 0.1 * MM, noise_grey=noise, seed=1)
    model = edge_model_from_image(img.image, img.scale, VisionParams(spacing=1 * MM))
    result = plan(model, PlannerParams())
    assert result.n_trials == sum(result.rejected.values()) + result.n_immobilizing


def _runs(curvature, params, window=2):
    return [(kind, len(idx)) for kind, idx in split_segments(np.asarray(curvature, float), params, window)]


def test_concave_hysteresis_keeps_a_noisy_bay_in_one_piece():
    """A bay whose curvature (35 /m) is near epsilon (25 /m at s = 0.8 mm) dips below epsilon in
    places; with hysteresis it stays one concave segment, with a plain threshold it splits."""
    s = 0.8 * MM
    rng = np.random.default_rng(3)
    side = rng.normal(0.0, 2.0, 60)  # straight sides: noise well below epsilon / 2
    bay = 35.0 + rng.normal(0.0, 3.0, 80)
    bay[[20, 21, 50, 70]] = [20.0, 22.0, 18.0, 21.0]
    curvature = np.concatenate([side, bay, side])
    params = VisionParams(spacing=s)
    assert params.concave_exit_epsilon() == pytest.approx(0.5 * params.epsilon())
    # one closed edge: the two sides join into one non-concave run across the wrap
    assert _runs(curvature, params) == [("concave", 80), ("non-concave", 120)]
    plain = VisionParams(spacing=s, concave_exit_curvature_threshold=params.epsilon())
    assert [kind for kind, _ in _runs(curvature, plain)].count("concave") == 4


def test_a_concave_kink_shorter_than_the_curvature_support_is_not_concave():
    """A kink of the border (a few points of strong positive curvature on a straight side) is
    not a concavity: the side stays one non-concave segment. A longer run is concave."""
    s = 0.8 * MM
    params = VisionParams(spacing=s)
    assert params.min_concave_run_length(2) == pytest.approx(6 * s)
    kink = np.zeros(200)
    kink[100:105] = 90.0
    assert _runs(kink, params) == [("non-concave", 200)]
    assert sorted(_runs(kink, VisionParams(spacing=s, min_concave_run=0.0))) == [
        ("concave", 5), ("non-concave", 195)]
    bay = np.zeros(200)
    bay[100:106] = 90.0
    assert sorted(_runs(bay, params)) == [("concave", 6), ("non-concave", 194)]
    # a hole's edge is one concave run all round, however few points it has
    assert _runs(np.full(5, 1 / MM), VisionParams(spacing=1 * MM), window=1) == [("concave", 5)]


def test_concave_hysteresis_parameters_are_checked():
    with pytest.raises(InvalidParameterError, match="concave_exit_curvature_threshold"):
        VisionParams(spacing=1 * MM, concave_exit_curvature_threshold=30.0)
    with pytest.raises(InvalidParameterError, match="min_concave_run"):
        VisionParams(min_concave_run=-1e-3)


def _square_image_model(params=None):
    ex = get_example("square-plain")
    img = render_shape(ex.shape, ex.render_pixel_size)
    return ex, img, edge_model_from_image(img.image, img.scale, params or VisionParams(spacing=ex.spacing))


def test_each_side_of_a_rendered_square_gets_the_analytic_points():
    """20 mm sides at s = 1 mm: 19 points each, at 1, 2, ..., 19 mm from a vertex (none within
    s of a corner), and the side's own direction as tangent right next to the corners."""
    ex, img, model = _square_image_model()
    px, s = ex.render_pixel_size, ex.spacing
    vertices = np.array(ex.shape.polygon().exterior.coords[:-1]) * [1, -1] + img.p_CP
    assert [seg.n_points for seg in model.segments] == [19] * 4
    for seg in model.segments:
        to_vertex = np.linalg.norm(seg.contacts[:, None] - vertices[None], axis=2).min(axis=1)
        assert to_vertex.min() > s - 0.5 * px
        along = np.sort(to_vertex[: len(to_vertex) // 2 + 1])
        np.testing.assert_allclose(along, s * np.arange(1, len(along) + 1), atol=0.5 * px)
        direction = seg.contacts[-1] - seg.contacts[0]
        direction /= np.linalg.norm(direction)
        for end in (0, -1):  # the points next to the corners
            t = seg.tangents[end]
            assert abs(t[0] * direction[1] - t[1] * direction[0]) < math.radians(0.05)
            assert seg.tangents[end] @ direction > 0
    # the old closed resampling loses the corner points and their margins
    _, _, closed = _square_image_model(VisionParams(spacing=s, corner_anchored=False))
    assert sum(seg.n_points for seg in closed.segments) < 4 * 19 - 4


def test_corners_are_placed_at_the_vertices_of_a_rendered_triangle():
    """Three convex corners found on the traced edge; the vertices (where the sides' tangent
    lines meet) lie within 0.6 pixel of the true ones (measured: 0.51 at the acute corner),
    and the sides measured vertex to vertex within a pixel of their lengths."""
    from drakegrasp.vision.edges_from_mask import corner_vertices, find_corners, smooth_closed

    ex = get_example("triangle")
    img = render_shape(ex.shape, ex.render_pixel_size)
    px = ex.render_pixel_size
    params = VisionParams(spacing=ex.spacing)
    model = edge_model_from_image(img.image, img.scale, params)
    outline = np.asarray(shapely.geometry.polygon.orient(model.material, 1.0).exterior.coords[:-1])
    curve = smooth_closed(outline, params.spacing, params.contour_smoothing_px * px, px)
    corners, _ = find_corners(curve, params, params.window(px))
    assert len(corners) == 3
    vertices, before, after = corner_vertices(curve, corners, params.corner_clearance_px * px, params.spacing)
    truth = np.array(ex.shape.polygon().exterior.coords[:-1]) * [1, -1] + img.p_CP
    assert np.linalg.norm(vertices[:, None] - truth[None], axis=2).min(axis=1).max() < 0.6 * px
    assert (before >= 0).all() and (after >= 0).all()
    sides = np.sort(np.linalg.norm(vertices - np.roll(vertices, -1, axis=0), axis=1))
    np.testing.assert_allclose(sides, np.sort([12 * MM, 20 * MM, math.hypot(12, 20) * MM]), atol=px)


@pytest.mark.parametrize("name", ["square-1", "square-3", "triangle"])
def test_image_contacts_are_the_analytic_contacts_in_either_frame(name):
    """Points are counted from the vertex the analytic rule counts from, whichever way the
    image's frame turns: in the camera frame C (z into the table) and in a z-up frame (rows
    reversed, frame T) there are as many image contacts as analytic ones, each within 0.75
    pixel of one (measured: 0.57 in C, 0.69 in T)."""
    from scipy.spatial import cKDTree

    ex, img, model_C = image_model(name)
    _, analytic, _ = example_model(name)
    px = ex.render_pixel_size
    truth = np.concatenate([seg.contacts for seg in analytic.segments])
    model_T = edge_model_from_image(np.ascontiguousarray(img.image[::-1]), img.scale,
                                    VisionParams(spacing=ex.spacing), frame="T")
    # p_C = (x_P, -y_P) + p_CP; reversing the rows turns y_C into -y_C
    for model, mirror, origin in ((model_C, [1, -1], img.p_CP), (model_T, [1, 1], img.p_CP * [1, -1])):
        contacts = np.concatenate([seg.contacts for seg in model.segments])
        assert len(contacts) == len(truth)
        distance, _ = cKDTree(truth * mirror + origin).query(contacts)
        assert distance.max() < 0.75 * px


def test_open_pieces_do_not_wrap_their_runs():
    """Between two corners, a concave run at each end of a piece stays two runs; on a closed
    edge the same labels are one run across the wrap."""
    s = 1 * MM
    params = VisionParams(spacing=s, min_concave_run=0.0)
    curvature = np.concatenate([np.full(5, 60.0), np.zeros(10), np.full(5, 60.0)])
    assert sorted(_runs(curvature, params, window=1)) == [("concave", 10), ("non-concave", 10)]
    split = [(kind, len(idx)) for kind, idx in split_segments(curvature, params, 1, closed=False)]
    assert split == [("concave", 5), ("non-concave", 10), ("concave", 5)]


def test_an_edge_without_corners_gets_the_analytic_count_of_a_circle():
    """A disc (no convex corner) is resampled uniformly all round with floor(P / s) - 1 points,
    as many as the analytic full circle carries."""
    _, _, disc = image_model("disc")
    _, analytic, _ = example_model("disc")
    assert len(disc.edges[0].points) == sum(seg.n_points for seg in analytic.segments) == 61


def test_corner_anchoring_parameters_are_checked():
    for name in ("corner_clearance_px", "piece_length_tolerance_px"):
        with pytest.raises(InvalidParameterError, match=name):
            VisionParams(**{name: -1.0})


def test_edge_depth_ratio_reads_each_borders_own_level():
    """A two-level part seen from 1 m: a border point takes the depth just inside it (its own
    level) over the plane's distance; a lone sample on the table is outvoted by its neighbours."""
    from drakegrasp.vision.camera import edge_surface_ratio

    depth = np.full((60, 60), 1.0)  # the table, 1 m from the camera
    depth[10:50, 10:50] = 0.99  # lower level, 10 mm high
    depth[20:40, 20:40] = 0.98  # top level, 20 mm high
    ratio = edge_surface_ratio(depth, plane_distance=0.98)
    # left borders of both levels (material to the right: outward normal -x), and a top border
    uv = np.array([[9.5, 30.0], [19.5, 30.0], [30.0, 19.5]])
    outward = np.array([[-1.0, 0.0], [-1.0, 0.0], [0.0, -1.0]])
    one_by_one = [ratio(uv[i:i + 1], outward[i:i + 1])[0] for i in range(3)]
    np.testing.assert_allclose(one_by_one, [0.99 / 0.98, 1.0, 1.0])
    # along one border, a sample that falls on the table (a notch of the mask) is dropped
    border = np.column_stack([np.full(20, 19.5), np.arange(20, 40, dtype=float)])
    normals = np.tile([-1.0, 0.0], (20, 1))
    depth[29, 21:23] = 1.0
    assert np.allclose(ratio(border, normals), 1.0)
    with pytest.raises(InvalidParameterError, match="plane distance"):
        edge_surface_ratio(depth, plane_distance=0.0)


def test_a_rotated_image_model_plans_the_rotated_grasp():
    """``rotated_model`` (a believed camera yaw): the same candidates and verdicts, the best
    grasp's contacts turned with the model; a model with analytic primitives is refused."""
    from drakegrasp.config import PlannerParams
    from drakegrasp.geometry.edges import edge_model_from_shape, rotated_model
    from drakegrasp.planning import plan

    ex = get_example("square-2")
    img = render_shape(ex.shape, ex.render_pixel_size)
    model = edge_model_from_image(img.image, img.scale, VisionParams(spacing=ex.spacing))
    params = PlannerParams(finger_radius=ex.finger_radius, path_displacement=ex.path_displacement,
                           robust_samples=0)
    angle = 0.01
    base, turned = plan(model, params), plan(rotated_model(model, angle), params)
    assert (turned.n_potential, turned.n_immobilizing) == (base.n_potential, base.n_immobilizing)
    R = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    expected = np.array([f.contact for f in base.best.fingers]) @ R.T
    assert np.allclose([f.contact for f in turned.best.fingers], expected, atol=1e-12)
    assert rotated_model(model, angle).material.area == pytest.approx(model.material.area, rel=1e-12)
    with pytest.raises(ValueError, match="primitives"):
        rotated_model(edge_model_from_shape(ex.shape, ex.spacing), angle)
