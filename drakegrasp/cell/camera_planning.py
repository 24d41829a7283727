"""Plan through the palm camera, and compare with the plan from the part's own outline.

The palm camera looks straight down with +X_C = +X_T and +Y_C = -Y_T. Its
image turned upside down (rows reversed) therefore has pixel axes along +x
and +y of T, so the vision stage's camera-plane coordinates of that image
are table coordinates shifted by the camera's position: the plan found on it
needs only a translation to be a plan in T. The plane is the part's top
(exact for a solid part; for a stepped sheet part, edges on lower levels
come out up to (z_top - z_edge) / H of their distance from the optical axis
too far in, H the camera height), and by default each edge is then moved to
the depth of its own level, read from the depth image.

The reference plan is the part's analytic outline, planned in P and moved to
T with the part's true pose X_TP. :func:`compare_plans` reports how far the
two agree (the goal: same segments, n_potential and best-grasp metrics within a
few percent, contacts within about one pixel's footprint); :func:`match_segments`
says whether the segments are the same ones, in the same places.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from drakegrasp.cell.camera import FirstView, first_view
from drakegrasp.geometry.edges import rotated_model


@dataclass(frozen=True)
class CameraPlan:
    """A plan through the camera and the plan from the outline, both in T, with their comparison."""

    view: FirstView
    camera: object  # PlanResult, frame "T"
    outline: object  # PlanResult, frame "T"
    comparison: dict
    camera_model: object = None  # EdgeModel, T shifted by -p_TC (see X_T_camera_model)
    outline_model: object = None  # EdgeModel in P (see view.X_TP)

    @property
    def X_T_camera_model(self) -> np.ndarray:
        """Pose (4 x 4) in T of the camera edge model's frame: a translation by the camera's x, y."""
        X = np.eye(4)
        X[:2, 3] = self.view.image.X_TC[:2, 3]
        return X

    def material_T(self):
        """The camera edge model's material (a shapely geometry) moved into T."""
        import shapely.affinity

        return shapely.affinity.translate(self.camera_model.material, *self.X_T_camera_model[:2, 3])

    def camera_in_model_frame(self):
        """The camera plan with its grasp moved back into the camera edge model's frame (for plots)."""
        return _moved(self.camera, np.eye(2), -self.X_T_camera_model[:2, 3], self.camera.frame)

    def to_dict(self) -> dict:
        return {"scene": self.view.to_dict(), "camera": self.camera.to_dict(), "outline": self.outline.to_dict(),
                "comparison": self.comparison}


def planner_params_for(view: FirstView, base=None, finger_radius: Optional[float] = None,
                       path_displacement: Optional[float] = None, spacing: Optional[float] = None,
                       n_fingers: Optional[int] = None):
    """Planner parameters (and the edge point spacing) of the scenario's part held by the
    scenario's fingertip, from :func:`~drakegrasp.catalog.settings.grasp_settings` (R_f the
    fingertip's contact radius on a real part; an example keeps its own); any length given here
    (m) or finger count wins."""
    from drakegrasp.catalog.settings import grasp_settings
    from drakegrasp.config import PlannerParams

    own = grasp_settings(view.part, view.fingertip)
    base = base or PlannerParams()
    pick = lambda given, default: default if given is None else given
    params = replace(base, finger_radius=pick(finger_radius, own.finger_radius),
                     path_displacement=pick(path_displacement, own.path_displacement),
                     n_fingers=pick(n_fingers, own.n_fingers))
    return params, pick(spacing, own.spacing)


def _moved(result, R: np.ndarray, t: np.ndarray, frame: str):
    """A PlanResult with its best grasp's points and normals moved by p -> R p + t (2D)."""
    if result.best is None:
        return replace(result, frame=frame)
    fingers = tuple(replace(f, contact=tuple(map(float, R @ f.contact + t)),
                            grasp_point=tuple(map(float, R @ f.grasp_point + t)),
                            normal=tuple(map(float, R @ f.normal))) for f in result.best.fingers)
    return replace(result, frame=frame, best=replace(result.best, fingers=fingers))


#: Yaw (rad) of the camera about the table's z below which its image axes are taken as the
#: table's (the cell's palm camera looks straight down with x along T's x; a believed pose that
#: is off by a yaw error turns the image's edge model by that yaw).
CAMERA_YAW_TOLERANCE = 1e-9


def camera_yaw(X_TC) -> float:
    """The camera's yaw (rad) about the table's z: the angle of its x axis in the table's plane."""
    X_TC = np.asarray(X_TC, float)
    return float(np.arctan2(X_TC[1, 0], X_TC[0, 0]))


def plan_camera_image(view: FirstView, planner_params, spacing: float, vision_params=None, planner: str = "fast",
                      edges_at_depth: bool = True):
    """Plan on the view's grey image: the result in T, and the edge model (see :class:`CameraPlan`).

    The pixels are mapped onto the plane of the part's top, turned by the camera's yaw
    (:func:`camera_yaw`: a believed pose's yaw error turns the plan with it); with ``edges_at_depth`` (the
    default) each edge point is then moved to the depth of its own level (the RGB-D camera's
    depth image, :func:`drakegrasp.vision.camera.edge_surface_ratio`), so that a stepped
    part's lower edges are not displaced by parallax. Measured (seed 1): the best grasp's
    contacts lie within 0.5 px of part1's true outline and 0.3 px of part2's (2.2 and 4.9 px
    on one plane), n_potential is 0.994 and 1.004 of the outline's (0.981 and 0.957), and
    every scene's segments still match the outline's one to one. part3's n_potential rises
    from 0.923 to 0.961 of the outline's, and the examples' near the camera from 0.94 to 1.
    """
    from drakegrasp.planning import plan
    from drakegrasp.vision import ImageScale, VisionParams, edge_model_from_image
    from drakegrasp.vision.camera import edge_surface_ratio

    image = view.image
    fx, fy, cx, cy, distance = image.plane_scale(view.part_height)
    height = image.gray.shape[0]
    scale = ImageScale.from_intrinsics(fx, fy, cx, height - 1 - cy, camera_height=distance)
    vparams = replace(vision_params or VisionParams(), spacing=spacing)
    ratio = edge_surface_ratio(np.ascontiguousarray(image.depth[::-1]), distance) if edges_at_depth else None
    model = edge_model_from_image(np.ascontiguousarray(image.gray[::-1]), scale, vparams, frame="T",
                                  depth_ratio=ratio)
    yaw = camera_yaw(image.X_TC)
    if abs(yaw) > CAMERA_YAW_TOLERANCE:  # the image's axes are the camera's: turn them into T's
        model = rotated_model(model, yaw)
    result = plan(model, planner_params, planner=planner)
    return _moved(result, np.eye(2), image.X_TC[:2, 3].copy(), "T"), model


def plan_outline(view: FirstView, planner_params, spacing: float, planner: str = "fast"):
    """Plan on the part's analytic outline: the result moved to T with X_TP, and the edge model in P."""
    from drakegrasp.geometry.edges import edge_model_from_shape
    from drakegrasp.catalog import get_example
    from drakegrasp.planning import plan

    shape = get_example(view.part).shape
    model = edge_model_from_shape(shape, spacing)
    result = plan(model, planner_params, planner=planner)
    return _moved(result, view.X_TP[:2, :2].copy(), view.X_TP[:2, 3].copy(), "T"), model


def reachable_contacts(result, model, R: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, list]:
    """The planner's feasible contacts of ``result`` (planned on ``model``) moved to T by
    p -> R p + t, the model segment of each, and the kind of every model segment."""
    points = result.grasp_points
    segment = np.asarray(points.segments, dtype=np.int64)[points.segment_of_point]
    return points.contacts @ R.T + t, segment, [seg.kind for seg in model.segments]


def _nearest(p: np.ndarray, q: np.ndarray, tolerance: float) -> np.ndarray:
    """Index of the nearest point of ``q`` to each point of ``p``; -1 where none lies within
    ``tolerance`` (m). The points of ``q`` are binned on a grid of cells ``tolerance`` wide, so
    only the 3 x 3 cells around a point are searched (scipy's k-d tree gives the same answer;
    its import alone costs ``plan --scene`` about 0.2 s)."""
    p, q = np.asarray(p, float).reshape(-1, 2), np.asarray(q, float).reshape(-1, 2)
    out = np.full(len(p), -1, dtype=np.int64)
    if len(q) == 0 or len(p) == 0 or not tolerance > 0:
        if len(q) and len(p) and tolerance == 0:
            d = np.hypot(p[:, None, 0] - q[None, :, 0], p[:, None, 1] - q[None, :, 1])
            hit = d.argmin(axis=1)
            out = np.where(d[np.arange(len(p)), hit] <= 0.0, hit, -1)
        return out
    origin = np.minimum(p.min(axis=0), q.min(axis=0)) - 2 * tolerance
    cell_q = np.floor((q - origin) / tolerance).astype(np.int64)
    cell_p = np.floor((p - origin) / tolerance).astype(np.int64)
    columns = int(max(cell_q[:, 0].max(), cell_p[:, 0].max())) + 3
    key_q = cell_q[:, 1] * columns + cell_q[:, 0]
    order = np.argsort(key_q, kind="stable")
    sorted_keys = key_q[order]
    best = np.full(len(p), np.inf)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            key = (cell_p[:, 1] + dy) * columns + cell_p[:, 0] + dx
            start = np.searchsorted(sorted_keys, key, side="left")
            count = np.searchsorted(sorted_keys, key, side="right") - start
            if not count.any():
                continue
            which = np.repeat(np.arange(len(p)), count)
            j = order[np.repeat(start - np.cumsum(count) + count, count) + np.arange(count.sum())]
            d = np.sqrt((p[which, 0] - q[j, 0]) ** 2 + (p[which, 1] - q[j, 1]) ** 2)
            # nearest first, ties to the lower index of q, as one pass over (point, distance, index)
            pick = np.lexsort((j, d, which))
            first = np.ones(len(pick), dtype=bool)
            first[1:] = which[pick][1:] != which[pick][:-1]
            w, dd, jj = which[pick][first], d[pick][first], j[pick][first]
            better = (dd < best[w]) | ((dd == best[w]) & (jj < out[w]))
            best[w[better]], out[w[better]] = dd[better], jj[better]
    return np.where(best <= tolerance, out, -1)


def _match_onto(a: tuple, b: tuple, tolerance: float) -> dict:
    """For each segment of ``a`` (a :func:`reachable_contacts` triple): its kind, whether most of
    its contacts have as nearest contact of ``b`` one of a segment of the same kind, and how
    many segments of ``b`` of that kind are nearest to its contacts."""
    points_a, seg_a, kinds_a = a
    points_b, seg_b, kinds_b = b
    nearest = _nearest(points_a, points_b, tolerance)
    out = {}
    for i in np.unique(seg_a):
        hit = nearest[seg_a == i]
        hit = seg_b[hit[hit >= 0]]
        same = np.array([kinds_b[j] == kinds_a[i] for j in hit], dtype=bool)
        out[int(i)] = (kinds_a[i], bool(same.sum() * 2 > np.count_nonzero(seg_a == i)),
                       len(np.unique(hit[same])))
    return out


def match_segments(camera: tuple, outline: tuple, tolerance: float) -> dict:
    """Segments of the camera and outline models matched by position (both in T).

    ``camera`` and ``outline`` are :func:`reachable_contacts` triples: only segments that
    keep a feasible contact take part, as in the planner. A segment is matched when most of
    its contacts have, as their nearest contact of the other model (within ``tolerance``), one
    of a segment of the same kind; an outline segment is split when the camera contacts
    nearest to it belong to more than one camera segment of its kind. Counting segments
    alone hides a bay split in two that makes up for a bay missed; matching by position
    does not. Consecutive outline segments (a side, its fillet, the next side) may match one
    camera segment, so only a split outline segment counts against the camera.
    """
    from drakegrasp.geometry.edges import CONCAVE, NON_CONCAVE

    cam, out = _match_onto(camera, outline, tolerance), _match_onto(outline, camera, tolerance)
    summary = {}
    for kind in (CONCAVE, NON_CONCAVE):
        summary[kind] = {
            "outline": sum(k == kind for k, _, _ in out.values()),
            "outline_matched": sum(k == kind and ok for k, ok, _ in out.values()),
            "outline_split": sum(k == kind and n > 1 for k, _, n in out.values()),
            "camera": sum(k == kind for k, _, _ in cam.values()),
            "camera_unmatched": sum(k == kind and not ok for k, ok, _ in cam.values())}
    summary["tolerance"] = tolerance
    summary["outline_unmatched_segments"] = sorted(i for i, (_, ok, _) in out.items() if not ok)
    summary["camera_unmatched_segments"] = sorted(i for i, (_, ok, _) in cam.items() if not ok)
    return summary


def match_tolerance(view: FirstView, spacing: float, outline_T: np.ndarray) -> float:
    """How far (m) a camera contact may lie from the outline contact it stands for: the edge
    point spacing plus the parallax bound of an edge on the table seen in the plane of the
    part's top (part height over camera height, times the outline's largest distance from the
    optical axis). A solid part's walls that face the axis, and a stepped part's lower levels,
    are seen that far out of place."""
    height = view.image.X_TC[2, 3]
    axis = view.image.X_TC[:2, 3]
    reach = float(np.linalg.norm(outline_T - axis, axis=1).max()) if len(outline_T) else 0.0
    return spacing + view.part_height / height * reach


def camera_best_on_outline(camera, outline, X_TP: np.ndarray, pixel_footprint: float) -> Optional[dict]:
    """The camera plan's best grasp executed on the true outline.

    Its contacts (in T) are carried to the nearest points of the part's analytic outline
    (the model ``outline`` was planned on, in P at pose ``X_TP``) and tested there with the reference planner's
    steps, exact tangents and motions (:func:`drakegrasp.planning.check_grasp.check_grasp`).
    ``contact_offset`` is the farthest a contact had to move: how far from the part's edge the
    vision put it;
    ``immobilizing`` whether the grasp, of the same type, is immobilizing there, else
    ``failed_step``; ``quality_ratio`` its Q_g against the outline plan's best: what
    executing the camera's choice gives on the real part. A different but near-equal optimum
    through the camera is then no disagreement.
    """
    from drakegrasp.planning.check_grasp import check_grasp
    from drakegrasp.planning.evaluation import grasp_quality
    from drakegrasp.planning.result import INSIDE_OUT

    found = outline.immobilizing
    if camera.best is None or outline.best is None or found is None or len(found) == 0:
        return None
    X_PT = np.linalg.inv(X_TP)
    contacts_T = np.array([f.contact for f in camera.best.fingers])
    contacts_P = contacts_T @ X_PT[:2, :2].T + X_PT[:2, 3]
    check = check_grasp(outline.context, contacts_P, camera.best.type == INSIDE_OUT)
    quality = grasp_quality(check.lambda_mean, check.area, float(found.lambda_mean.max()), float(found.area.max()),
                            outline.context.params)
    offset = float(check.offsets.max())
    return {"contact_offset": offset, "contact_offset_pixels": offset / pixel_footprint,
            "immobilizing": check.immobilizing, "failed_step": check.failed_step,
            "ceva_residual": check.ceva_residual,
            "quality_ratio": quality / outline.best.quality if check.immobilizing else None}


def compare_plans(camera, outline, pixel_footprint: float, segment_match: Optional[dict] = None) -> dict:
    """How a plan through the camera agrees with the plan from the outline (both in T)."""
    out = {"pixel_footprint": pixel_footprint,
           "segments": {"camera": {k: camera.edge_summary.get(k) for k in ("n_concave_segments",
                                                                            "n_non_concave_segments")},
                        "outline": {k: outline.edge_summary.get(k) for k in ("n_concave_segments",
                                                                              "n_non_concave_segments")}},
           "segments_used": {"camera": camera.segments_used, "outline": outline.segments_used},
           "n_potential_ratio": camera.n_potential / outline.n_potential if outline.n_potential else None,
           "n_immobilizing": {"camera": camera.n_immobilizing, "outline": outline.n_immobilizing}}
    if segment_match is not None:
        out["segment_match"] = segment_match
    if camera.best is None or outline.best is None:
        out["best"] = None
        return out
    out["best"] = {name: {"camera": getattr(camera.best, name), "outline": getattr(outline.best, name),
                          "relative_difference": getattr(camera.best, name) / getattr(outline.best, name) - 1.0}
                   for name in ("lambda_mean", "area")}
    c_cam = np.array([f.contact for f in camera.best.fingers])
    c_out = np.array([f.contact for f in outline.best.fingers])
    # Contacts matched to the nearest outline contact: the two planners may list fingers in other orders.
    distance = np.linalg.norm(c_cam[:, None, :] - c_out[None, :, :], axis=2).min(axis=1)
    out["contact_distance"] = {"max": float(distance.max()), "max_pixels": float(distance.max() / pixel_footprint)}
    return out


def plan_through_camera(scenario, planner_params=None, vision_params=None, planner: str = "fast",
                        view: Optional[FirstView] = None, edges_at_depth: bool = True, **overrides) -> CameraPlan:
    """Render the scenario's first palm image, plan on it and on the outline, and compare (all in T).

    ``overrides`` (finger_radius, path_displacement, spacing in m; n_fingers) replace the
    part's own settings, see :func:`planner_params_for`.
    """
    view = view or first_view(scenario)
    params, spacing = planner_params_for(view, planner_params, **overrides)
    camera, camera_model = plan_camera_image(view, params, spacing, vision_params, planner, edges_at_depth)
    outline, outline_model = plan_outline(view, params, spacing, planner)
    camera_contacts = reachable_contacts(camera, camera_model, np.eye(2), view.image.X_TC[:2, 3])
    outline_contacts = reachable_contacts(outline, outline_model, view.X_TP[:2, :2], view.X_TP[:2, 3])
    matched = match_segments(camera_contacts, outline_contacts,
                             match_tolerance(view, spacing, outline_contacts[0]))
    footprint = view.image.pixel_footprint(view.part_height)
    comparison = compare_plans(camera, outline, footprint, matched)
    comparison["camera_best_on_outline"] = camera_best_on_outline(camera, outline, view.X_TP, footprint)
    return CameraPlan(view, camera, outline, comparison, camera_model, outline_model)
