"""The fast vision against the readable one: the same edge model, on many images.

Both implementations must give the same edges and segments (kinds, edges, point counts,
point indices) and the same points, tangents, normals and curvature. On the machine this
was written on they agree to the last bit (the fast code repeats every floating-point
operation of the readable one in the same order; ``drakegrasp.benchmarks.vision`` reports it);
the tolerances below allow for a numpy or scipy that sums in another order, and are still
far below anything a grasp could notice. The building blocks (the smoothing, the isolines,
the fits, the segment labelling) are compared to the last bit with what they replace.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, strategies as st

from drakegrasp.catalog import get_example
from drakegrasp.config import VisionParams
from drakegrasp.errors import ImageError, InvalidParameterError
from drakegrasp.geometry.shapes import Arc, Line, Shape, circle_loop, polygon_loop
from drakegrasp.vision import ImageScale, edge_model_from_image
from drakegrasp.vision.camera import edge_surface_ratio
from drakegrasp.vision.render import render_shape

MM = 1e-3
#: Largest difference (m) allowed between the two implementations' edge points (a picometre;
#: a pixel's footprint is 1e-5 to 1e-3 m). Measured: 0 (identical).
POSITION_TOLERANCE_M = 1e-12
#: Largest difference allowed between their unit tangents and normals (components). Measured: 0.
DIRECTION_TOLERANCE = 1e-12
#: Largest relative difference allowed between their curvatures (1/m over 1/m), beyond an
#: absolute CURVATURE_ATOL_PER_M (1/m; a straight side's curvature is noise of about 1 /m).
#: Measured: 0.
CURVATURE_RTOL = 1e-9
CURVATURE_ATOL_PER_M = 1e-9
#: Largest difference (m^2) allowed between the areas of their material polygons (a
#: thousandth of a square micrometre). Measured: 0.
MATERIAL_AREA_TOLERANCE_M2 = 1e-15

DATA = Path(__file__).resolve().parents[1] / "data" / "vision"
PALM_IMAGES = sorted(p.stem for p in DATA.glob("*.json"))


def differences(fast, readable) -> list[str]:
    """What differs between two edge models beyond the tolerances (empty when they agree)."""
    out = []
    if len(fast.edges) != len(readable.edges):
        return [f"{len(fast.edges)} edges against {len(readable.edges)}"]
    for i, (a, b) in enumerate(zip(fast.edges, readable.edges)):
        if a.kind != b.kind or len(a.points) != len(b.points):
            out.append(f"edge {i}: {a.kind} with {len(a.points)} points against {b.kind} with {len(b.points)}")
            continue
        for name, tol in (("points", POSITION_TOLERANCE_M), ("tangents", DIRECTION_TOLERANCE),
                          ("normals", DIRECTION_TOLERANCE)):
            d = float(np.abs(getattr(a, name) - getattr(b, name)).max(initial=0.0))
            if not d <= tol:
                out.append(f"edge {i}: {name} differ by {d:.3g}")
        if not np.allclose(a.curvature, b.curvature, rtol=CURVATURE_RTOL, atol=CURVATURE_ATOL_PER_M):
            out.append(f"edge {i}: curvature differs")
    if len(fast.segments) != len(readable.segments):
        out.append(f"{len(fast.segments)} segments against {len(readable.segments)}")
    for i, (a, b) in enumerate(zip(fast.segments, readable.segments)):
        if (a.kind, a.edge_index, a.edge_kind) != (b.kind, b.edge_index, b.edge_kind):
            out.append(f"segment {i}: {a.kind} on edge {a.edge_index} against {b.kind} on edge {b.edge_index}")
        elif not np.array_equal(a.point_indices, b.point_indices):
            out.append(f"segment {i}: points {a.point_indices[[0, -1]]} against {b.point_indices[[0, -1]]}")
        elif float(np.abs(a.contacts - b.contacts).max(initial=0.0)) > POSITION_TOLERANCE_M:
            out.append(f"segment {i}: contacts differ")
    if abs(fast.material.area - readable.material.area) > MATERIAL_AREA_TOLERANCE_M2:
        out.append(f"material area {fast.material.area} against {readable.material.area}")
    if (fast.frame, fast.pixel_size, fast.info) != (readable.frame, readable.pixel_size, readable.info):
        out.append("frame, pixel size or info differ")
    return out


def both(image, scale, params, **kwargs):
    fast = edge_model_from_image(image, scale, params, implementation="fast", **kwargs)
    readable = edge_model_from_image(image, scale, params, implementation="readable", **kwargs)
    return fast, readable


def assert_same(image, scale, params, **kwargs):
    fast, readable = both(image, scale, params, **kwargs)
    assert differences(fast, readable) == []
    return fast


def _rotate(p, c, s, dx, dy):
    return (c * p[0] - s * p[1] + dx, s * p[0] + c * p[1] + dy)


def posed(shape: Shape, angle: float, dx: float = 0.0, dy: float = 0.0) -> Shape:
    """``shape`` turned by ``angle`` (rad) about P's origin and moved by (dx, dy) (m)."""
    c, s = math.cos(angle), math.sin(angle)

    def move(prim):
        if isinstance(prim, Line):
            return Line(_rotate(prim.start, c, s, dx, dy), _rotate(prim.end, c, s, dx, dy))
        return Arc(_rotate(prim.center, c, s, dx, dy), prim.radius, prim.start_angle + angle, prim.sweep)

    return Shape(shape.name, tuple(move(p) for p in shape.outside),
                 tuple(tuple(move(p) for p in hole) for hole in shape.holes))


@pytest.mark.parametrize("name", ["triangle", "square-1", "square-2", "square-3", "square-plain", "disc",
                                  "plate-holes"])
@pytest.mark.parametrize("angle, pixel_factor", [(0.0, 1.0), (0.37, 1.7), (1.9, 0.6), (-2.6, 2.9)])
def test_rendered_examples_give_the_same_model(name, angle, pixel_factor):
    ex = get_example(name)
    px = ex.render_pixel_size * pixel_factor
    img = render_shape(posed(ex.shape, angle, 0.31 * px, -0.17 * px), px)
    assert_same(img.image, img.scale, VisionParams(spacing=ex.spacing))


@pytest.mark.parametrize("name, pixel_size", [("part1", 0.5 * MM), ("part2", 0.45 * MM), ("part3", 0.6 * MM),
                                              ("bench-1m", 0.3 * MM)])
def test_rendered_parts_give_the_same_model(name, pixel_size):
    ex = get_example(name)
    img = render_shape(posed(ex.shape, 0.8), pixel_size, noise_grey=3.0, seed=2)
    assert_same(img.image, img.scale, VisionParams(spacing=ex.spacing))


@given(w=st.floats(8, 40), h=st.floats(8, 30), hole_r=st.floats(0.2, 3.5), noise=st.floats(0, 15),
       angle=st.floats(0, math.pi), px=st.sampled_from([0.05, 0.1, 0.17]), seed=st.integers(0, 3))
def test_random_rendered_parts_give_the_same_model(w, h, hole_r, noise, angle, px, seed):
    """Rectangles with a hole, at any angle, pixel size and noise (specks included)."""
    corners = [(0, 0), (w, 0), (w, h), (0, h)]
    shape = Shape("r", polygon_loop([(x * MM, y * MM) for x, y in corners]),
                  (circle_loop((w / 2 * MM, h / 2 * MM), hole_r * MM),))
    img = render_shape(posed(shape, angle), px * MM, noise_grey=noise, seed=seed)
    assert_same(img.image, img.scale, VisionParams(spacing=1 * MM))


def _palm(name):
    meta = json.loads((DATA / f"{name}.json").read_text())
    import cv2

    grey = cv2.imread(str(DATA / meta["image"]), cv2.IMREAD_GRAYSCALE)
    depth = np.load(DATA / meta["depth"])["depth"] if meta["depth"] else None
    return meta, grey, depth


def test_the_palm_camera_images_are_there():
    assert len(PALM_IMAGES) >= 12 and {"part1-a", "part2-a", "part3-a"} <= set(PALM_IMAGES)
    for name in PALM_IMAGES:
        meta, grey, depth = _palm(name)
        assert grey.shape == (meta["intrinsics"]["height"], meta["intrinsics"]["width"])
        assert depth is None or depth.shape == grey.shape
        assert np.asarray(meta["X_TC"]).shape == (4, 4) and np.asarray(meta["X_TP"]).shape == (4, 4)


@pytest.mark.parametrize("name", PALM_IMAGES)
def test_palm_camera_images_give_the_same_model(name):
    """As ``drakegrasp plan IMAGE.png --intrinsics ... --camera-height ...`` sees them."""
    meta, grey, _ = _palm(name)
    k = meta["intrinsics"]
    scale = ImageScale.from_intrinsics(k["fx"], k["fy"], k["cx"], k["cy"], meta["camera_height_above_top"])
    model = assert_same(grey, scale, VisionParams(spacing=meta["spacing"]))
    assert model.n_concave + model.n_non_concave >= 1


@pytest.mark.parametrize("name", [n for n in PALM_IMAGES if n.startswith("part")])
def test_palm_camera_images_through_the_cell_give_the_same_model(name):
    """As :func:`drakegrasp.cell.camera_planning.plan_camera_image` sees them: rows reversed,
    frame T, each edge at the depth of its own level."""
    meta, grey, depth = _palm(name)
    k, distance = meta["intrinsics"], meta["camera_height_above_top"]
    scale = ImageScale.from_intrinsics(k["fx"], k["fy"], k["cx"], grey.shape[0] - 1 - k["cy"], distance)
    ratio = edge_surface_ratio(np.ascontiguousarray(depth[::-1]), distance)
    assert_same(np.ascontiguousarray(grey[::-1]), scale, VisionParams(spacing=meta["spacing"]), frame="T",
                depth_ratio=ratio)


@pytest.mark.parametrize("params", [
    VisionParams(spacing=1 * MM, threshold_level=100.0),
    VisionParams(spacing=1 * MM, subpixel_edges=False),
    VisionParams(spacing=1 * MM, morphology_radius_px=0, image_smoothing_px=0.0),
    VisionParams(spacing=1 * MM, image_smoothing_px=1.6, contour_smoothing_px=0.0),
    VisionParams(spacing=1 * MM, corner_anchored=False, closed_count_like_outline=False),
    VisionParams(spacing=1 * MM, curvature_smoothing_points=1.5, tangent_window=3, min_segment_points=4),
    VisionParams(spacing=0.8 * MM, morphology_radius_px=2, min_region_area_px=60)])
def test_every_choice_of_the_vision_parameters_gives_the_same_model(params):
    ex = get_example("plate-holes")
    img = render_shape(posed(ex.shape, 0.5), 0.13 * MM, noise_grey=4.0, seed=5)
    assert_same(img.image, img.scale, params)


def test_specks_small_holes_and_a_part_near_the_border():
    """Specks that survive the opening (so the regions are labelled), holes smaller than the
    minimum area (filled), and a part two pixels from the image's edge (the crop meets it)."""
    shape = Shape("plate", polygon_loop([(0, 0), (30 * MM, 0), (30 * MM, 20 * MM), (0, 20 * MM)]),
                  (circle_loop((8 * MM, 10 * MM), 4 * MM), circle_loop((20 * MM, 7 * MM), 0.25 * MM),
                   circle_loop((22 * MM, 14 * MM), 0.2 * MM)))
    px = 0.1 * MM
    img = render_shape(shape, px, margin=2.5 * px)
    image = img.image.copy()
    assert image[0].max() < 100 and image[3].max() > 100  # the part is two pixels from the top
    near_border = assert_same(image, img.scale, VisionParams(spacing=1 * MM))
    far = render_shape(shape, px).image.copy()
    far[3:9, 3:9] = 255  # specks in the table's corners, larger than the opening
    far[-9:-3, -12:-4] = 255
    assert_same(far, img.scale, VisionParams(spacing=1 * MM))
    assert len(near_border.edges) == 2  # the two small holes are filled


def test_a_border_through_a_pixel_centre_falls_back_to_the_readable_tracer():
    """A grey level whose coverage is exactly 1/2, unsmoothed, puts the isoline through pixel
    centres, where scikit-image's chaining depends on the order it meets points: the fast
    tracer hands such images to the readable one."""
    from drakegrasp.vision import fast_trace
    from drakegrasp.vision.fast_mask import grey_part_mask

    image = np.zeros((60, 80), np.uint8)
    image[15:45, 20:60] = 200
    image[15:45, 19] = 100  # coverage (100 - 0) / (200 - 0) = 1/2
    params = VisionParams(spacing=1 * MM, image_smoothing_px=0.0, morphology_radius_px=0)
    part = grey_part_mask(image, params)
    high = fast_trace.above_level(part.code, part.values, 0.0, False)
    ul = fast_trace.crossed_squares(high)
    corners = fast_trace.corner_values(part.code, part.values, ul, 0.0, False)
    assert fast_trace.isolines(high, ul, corners, part.row0 + 2, part.col0 + 2) is None
    assert_same(image, ImageScale.from_pixel_size(0.1 * MM), params)


def test_colour_float_and_depth_images_give_the_same_model():
    ex = get_example("square-2")
    img = render_shape(posed(ex.shape, 1.1), 0.09 * MM, noise_grey=2.0, seed=3)
    params = VisionParams(spacing=ex.spacing)
    colour = np.stack([img.image, img.image, np.clip(img.image.astype(int) + 7, 0, 255).astype(np.uint8)], axis=2)
    assert_same(colour, img.scale, params)
    assert_same(img.image.astype(float) * 0.97 + 0.3, img.scale, params)
    depth = np.where(img.image > 100, 0.3 - 1.5 * MM, 0.3)
    assert_same(depth, img.scale, params, depth=True)
    assert_same(depth, img.scale, params, depth=True, table_depth=0.3)


def test_images_rows_reversed_in_a_z_up_frame_give_the_same_model():
    ex = get_example("square-3")
    img = render_shape(posed(ex.shape, -0.7), ex.render_pixel_size)
    assert_same(np.ascontiguousarray(img.image[::-1]), img.scale, VisionParams(spacing=ex.spacing), frame="T")
    assert_same(img.image[::-1], img.scale, VisionParams(spacing=ex.spacing), frame="T")  # a view, not a copy
    assert_same(np.asfortranarray(img.image), img.scale, VisionParams(spacing=ex.spacing))


def test_short_sides_and_thin_parts_give_the_same_model():
    """A side shorter than two spacings between two corners gets no points (its piece is
    empty); a part too thin to hold pixels two steps from its edge has the mask for coverage."""
    pentagon = Shape("short side", polygon_loop([(0, 0), (20 * MM, 0), (21.2 * MM, 1.3 * MM),
                                                (20 * MM, 15 * MM), (0, 12 * MM)]))
    img = render_shape(pentagon, 0.07 * MM)
    model = assert_same(img.image, img.scale, VisionParams(spacing=1 * MM))
    assert len(model.edges[0].points) > 0
    # a side 2.5 s long between two corners gets one point (the readable code fits it alone)
    one_point = Shape("one point", polygon_loop([(0, 0), (20 * MM, 0), (21.8 * MM, 1.7 * MM),
                                                (20 * MM, 15 * MM), (0, 12 * MM)]))
    img = render_shape(posed(one_point, 0.3), 0.07 * MM)
    assert_same(img.image, img.scale, VisionParams(spacing=1 * MM))
    thin = np.zeros((40, 90), np.uint8)
    thin[18:22, 10:80] = 220
    thin[17, 10:80] = 90
    assert_same(thin, ImageScale.from_pixel_size(0.1 * MM), VisionParams(spacing=0.5 * MM))


@pytest.mark.parametrize("image, params, message", [
    (np.zeros((50, 50), np.uint8), VisionParams(), "single grey level"),
    (np.full((50, 50), 77, np.uint8), VisionParams(), "single grey level"),
    (np.zeros((1, 1), np.uint8), VisionParams(), "too small"),
    (np.pad(np.full((50, 20), 200, np.uint8), ((0, 0), (0, 30))), VisionParams(), "border"),
    (np.pad(np.full((1, 1), 255, np.uint8), 25), VisionParams(), "no part"),
    (np.pad(np.full((4, 4), 255, np.uint8), 25), VisionParams(), "no part"),
    (np.pad(np.full((9, 9), 120, np.uint8), 25), VisionParams(threshold_level=200.0), "no part")])
def test_both_implementations_refuse_the_same_images(image, params, message):
    for implementation in ("fast", "readable"):
        with pytest.raises(ImageError, match=message):
            edge_model_from_image(image, ImageScale.from_pixel_size(1e-3), params, implementation=implementation)
    if message == "no part" and params.threshold_level is None:  # the same masks as depth images
        depth = np.where(image > 0, 0.49, 0.5)
        for implementation in ("fast", "readable"):
            with pytest.raises(ImageError, match=message):
                edge_model_from_image(depth, ImageScale.from_pixel_size(1e-3), params, depth=True,
                                      implementation=implementation)


def test_both_implementations_refuse_a_depth_image_without_depth():
    for implementation in ("fast", "readable"):
        with pytest.raises(ImageError, match="no valid"):
            edge_model_from_image(np.full((50, 50), np.nan), ImageScale.from_pixel_size(1e-3), depth=True,
                                  implementation=implementation)


def test_an_unknown_implementation_is_refused():
    with pytest.raises(InvalidParameterError, match="implementation"):
        edge_model_from_image(np.zeros((50, 50), np.uint8), ImageScale.from_pixel_size(1e-3), implementation="slow")


def test_numpy_smoothing_is_scipys_to_the_last_bit():
    from scipy import ndimage

    from drakegrasp.vision import filters
    from drakegrasp.vision.fast_trace import exact_smoothing

    rng = np.random.default_rng(7)
    for _ in range(60):
        n, sigma = int(rng.integers(1, 50)), float(rng.uniform(0.05, 9.0))
        x = rng.normal(size=(n, 2)) * rng.uniform(1e-3, 1e2)
        for mode in filters.MODES:
            assert np.array_equal(filters.gaussian_filter1d(x, sigma, mode),
                                  ndimage.gaussian_filter1d(x, sigma, axis=0, mode=mode))
    for _ in range(20):
        image, sigma = rng.uniform(size=tuple(rng.integers(1, 30, 2))), float(rng.uniform(0.1, 3.0))
        assert np.array_equal(filters.gaussian_filter(image, sigma), ndimage.gaussian_filter(image, sigma))
        points = np.flatnonzero(rng.uniform(size=image.size) < 0.3)
        code = np.arange(image.size).reshape(image.shape)  # one value per pixel
        assert np.array_equal(exact_smoothing(code, image.ravel(), points, sigma, reflect=True),
                              ndimage.gaussian_filter(image, sigma).ravel()[points])


def test_the_isolines_are_scikit_images_contours():
    """Random smooth fields with many borders, saddles among them: the same contours, in the
    same order, from the same start points, point for point."""
    from scipy import ndimage
    from skimage.measure import find_contours

    from drakegrasp.vision import fast_trace

    rng = np.random.default_rng(11)
    saddles = 0
    for _ in range(12):
        field = ndimage.gaussian_filter(rng.normal(size=(70, 90)), 2.5)
        field = np.pad(0.5 + field / (3 * field.std()), 3, constant_values=0.0)
        high = field > fast_trace.LEVEL
        ul = fast_trace.crossed_squares(high)
        code = np.arange(field.size).reshape(field.shape)
        corners = fast_trace.corner_values(code, field.ravel(), ul, 0.0, reflect=False)
        ours = fast_trace.isolines(high, ul, corners, 0, 0)
        theirs = find_contours(field, fast_trace.LEVEL)
        assert ours is not None and len(ours) == len(theirs)
        assert all(np.array_equal(a, b) for a, b in zip(ours, theirs))
        w = high.shape[1]
        case = high.ravel()[ul] + 2 * high.ravel()[ul + 1] + 4 * high.ravel()[ul + w] + 8 * high.ravel()[ul + w + 1]
        saddles += int(np.isin(case, (6, 9)).sum())
    assert saddles > 0


def test_segments_of_many_edges_at_once_are_the_readable_ones():
    from drakegrasp.vision.edges_from_mask import split_segments
    from drakegrasp.vision.fast_segments import split_all

    rng = np.random.default_rng(5)
    for _ in range(400):
        params = VisionParams(spacing=float(rng.choice([0.8 * MM, 1 * MM])),
                              curvature_smoothing_points=float(rng.choice([0.0, 1.5])),
                              min_segment_points=int(rng.integers(1, 4)),
                              min_concave_run=[None, 0.0, 3 * MM][int(rng.integers(3))])
        window, closed = int(rng.integers(1, 4)), bool(rng.integers(2))
        lengths = rng.integers(0 if not closed else 1, 40, int(rng.integers(1, 6)))
        curvatures = [rng.choice([0.0, 30.0, -200.0, 60.0], size=n, p=[0.4, 0.3, 0.1, 0.2]) + rng.normal(0, 8, n)
                      for n in lengths]
        runs = split_all(np.concatenate(curvatures), lengths, params, window, closed)
        for curvature, got in zip(curvatures, runs):
            want = split_segments(curvature, params, window, closed) if len(curvature) else []
            assert [k for k, _ in got] == [k for k, _ in want]
            assert all(np.array_equal(a, b) for (_, a), (_, b) in zip(got, want))


def test_the_depth_factor_along_a_border_is_the_scipy_one():
    """edge_surface_ratio's running median and Gaussian (numpy only) against scipy's, on a palm
    camera image's depth and its traced borders."""
    from scipy import ndimage

    from drakegrasp.vision.camera import (EDGE_DEPTH_MEDIAN_POINTS, EDGE_DEPTH_OFFSET_PX,
                                          EDGE_DEPTH_SMOOTHING_POINTS, running_median)
    from drakegrasp.vision.edges_from_mask import outward_normals_px, trace_borders
    from drakegrasp.vision.mask import coverage, grey_mask

    meta, grey, depth = _palm("part2-a")
    distance = meta["camera_height_above_top"]
    params = VisionParams(spacing=meta["spacing"])
    mask = grey_mask(grey, params)
    ratio = edge_surface_ratio(depth, distance)
    rng = np.random.default_rng(2)
    for uv in trace_borders(mask, params, coverage(grey, mask)):
        outward = outward_normals_px(uv)
        inside = uv - EDGE_DEPTH_OFFSET_PX * outward
        cols = np.clip(np.rint(inside[:, 0]).astype(int), 0, depth.shape[1] - 1)
        rows = np.clip(np.rint(inside[:, 1]).astype(int), 0, depth.shape[0] - 1)
        edge = depth.astype(float)[rows, cols] / distance
        steps = ndimage.median_filter(edge, size=EDGE_DEPTH_MEDIAN_POINTS, mode="wrap")
        want = ndimage.gaussian_filter1d(steps, EDGE_DEPTH_SMOOTHING_POINTS, mode="wrap")
        assert np.array_equal(ratio(uv, outward), want)
    for _ in range(100):
        x = rng.choice([1.0, 0.99, 1.01], size=int(rng.integers(1, 30)))
        size = int(rng.integers(1, 12))
        assert np.array_equal(running_median(x, size), ndimage.median_filter(x, size=size, mode="wrap"))


def test_the_batched_fits_are_the_einsum_fits():
    """The pieces' quadratic fits, all at once, against the readable code's ``einsum`` normal
    equations and ``solve`` piece by piece, on random designs of pieces of one point, two and
    many, and of a single point alone (whose sums numpy would take pairwise)."""
    from drakegrasp.vision.fast_edges import _fit

    rng = np.random.default_rng(9)
    for lengths in [[1]] * 5 + [list(rng.choice([1, 1, 2, 3, 17], size=6)) for _ in range(25)]:
        x = rng.normal(size=(int(sum(lengths)), 17)) * rng.uniform(0.1, 5.0)
        on_curve = rng.normal(size=x.shape + (2,)) * 0.1
        got = _fit(x, on_curve)
        start = 0
        for n in lengths:
            design = np.stack([np.ones_like(x[start:start + n]), x[start:start + n], x[start:start + n] ** 2], axis=2)
            want = np.linalg.solve(np.einsum("nmi,nmj->nij", design, design),
                                   np.einsum("nmi,nmk->nik", design, on_curve[start:start + n]))
            assert np.array_equal(got[start:start + n], want)
            start += n


def test_pieces_fitted_together_are_the_pieces_fitted_one_by_one():
    """Pieces of one, two and many points, and an edge with a single piece point."""
    from drakegrasp.vision import edges_from_mask as readable
    from drakegrasp.vision.fast_edges import piece_geometry

    rng = np.random.default_rng(4)
    angles = np.sort(rng.uniform(0, 2 * np.pi, 40))
    ring = np.column_stack([np.cos(angles), np.sin(angles)]) * (10 * MM + rng.normal(0, 0.05 * MM, (40, 1)))
    curve = readable.smooth_closed(ring, 1 * MM, 0.1 * MM, 0.1 * MM)
    for _ in range(20):
        pieces = []
        for n in rng.choice([1, 1, 2, 5, 12], size=int(rng.choice([1, 4]))):
            start = float(rng.uniform(0, curve.period / 2))
            end = start + (n + 1.5) * MM
            pieces.append((start + MM * np.arange(1, n + 1), start, end))
        points, tangents, curvature, _ = piece_geometry([curve], [pieces], 2, 1 * MM, 0.4 * MM)
        i = 0
        for t, start, end in pieces:
            p, tan = readable.piece_geometry(curve, t, start, end, 2, 1 * MM, 0.4 * MM)
            assert np.array_equal(points[i:i + len(t)], p) and np.array_equal(tangents[i:i + len(t)], tan)
            assert np.array_equal(curvature[i:i + len(t)], readable.piece_curvature(p, tan))
            i += len(t)
