"""Matplotlib figures of a plan: edges and segments, the best grasp, and Q_g over the grasps."""

from __future__ import annotations

import numpy as np

from drakegrasp.geometry.edges import CONCAVE, EdgeModel
from drakegrasp.planning.result import PlanResult

CONCAVE_COLOUR, NON_CONCAVE_COLOUR, EDGE_COLOUR = "#d62728", "#1f77b4", "#bbbbbb"
GRASP_COLOUR, FINGER_COLOUR = "#2ca02c", "#ff7f0e"


def plan_figure(model: EdgeModel, result: PlanResult, title: str = ""):
    """A matplotlib Figure: left, the part with its segments and the best grasp; right, Q_g of
    every immobilizing grasp over (lambda_mean, area). The caller saves or shows it."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Polygon

    mm = 1e3
    fig = Figure(figsize=(12, 5.5))
    ax, axq = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.25, 1]})
    material = model.material
    for ring in [material.exterior, *material.interiors]:
        xy = np.asarray(ring.coords) * mm
        ax.fill(xy[:, 0], xy[:, 1], color="#f2f2f2", zorder=0) if ring is material.exterior else \
            ax.fill(xy[:, 0], xy[:, 1], color="white", zorder=0)
        ax.plot(xy[:, 0], xy[:, 1], color=EDGE_COLOUR, lw=0.8, zorder=1)
    for seg in model.segments:
        colour = CONCAVE_COLOUR if seg.kind == CONCAVE else NON_CONCAVE_COLOUR
        ax.plot(seg.contacts[:, 0] * mm, seg.contacts[:, 1] * mm, ".", ms=3, color=colour, zorder=2)
    ax.plot([], [], ".", color=CONCAVE_COLOUR, label="concave segment")
    ax.plot([], [], ".", color=NON_CONCAVE_COLOUR, label="non-concave segment")
    radius = result.params["finger_radius"] * mm
    if result.best is not None:
        g = np.array([f.grasp_point for f in result.best.fingers]) * mm
        c = np.array([f.contact for f in result.best.fingers]) * mm
        ax.add_patch(Polygon(g, closed=True, fill=False, ec=GRASP_COLOUR, lw=1.5, zorder=3,
                             label=f"best grasp ({result.best.type})"))
        for p in g:
            ax.add_patch(Circle(p, radius, fc=FINGER_COLOUR, ec="k", alpha=0.6, zorder=4))
        ax.plot(c[:, 0], c[:, 1], "kx", ms=6, zorder=5, label="contacts")
    ax.set_aspect("equal")
    if model.frame == "C":
        ax.invert_yaxis()  # image convention: y down
    ax.set_xlabel(f"x_{model.frame} (mm)")
    ax.set_ylabel(f"y_{model.frame} (mm)")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title or "edge model and best grasp")

    found = result.immobilizing
    if found is not None and len(found):
        sc = axq.scatter(found.lambda_mean, found.area * mm * mm, c=found.quality, cmap="viridis", s=12)
        fig.colorbar(sc, ax=axq, label="Q_g")
        robustness = found.robustness if len(found.robustness) == len(found) else np.full(len(found), np.nan)
        threshold = result.robust_choice.get("threshold") if result.robust_choice else None
        tried = np.isfinite(robustness)
        if threshold is not None and tried.any():
            low = tried & (robustness < threshold)
            axq.plot(found.lambda_mean[low], found.area[low] * mm * mm, "x", color="0.35", ms=6,
                     label=f"robustness below {threshold:g}")
        if result.best is not None:
            label = "optimum" + ("" if result.best.robustness is None else
                                 f" (robustness {result.best.robustness:.2f})")
            axq.plot(result.best.lambda_mean, result.best.area * mm * mm, "r*", ms=14, label=label)
            top = int(np.argmax(found.quality))
            if found.quality[top] > result.best.quality and np.isfinite(robustness[top]):
                axq.plot(found.lambda_mean[top], found.area[top] * mm * mm, "*", mfc="none", mec="r", ms=14,
                         label=f"highest Q_g (robustness {robustness[top]:.2f})")
            axq.legend(loc="best", fontsize=8)
        axq.set_xlabel("lambda_mean (stiffness)")
        axq.set_ylabel("grasp polygon area (mm^2)")
        axq.set_title(f"Q_g over {len(found)} immobilizing grasps")
    else:
        axq.text(0.5, 0.5, result.message, ha="center", va="center", wrap=True, fontsize=9)
        axq.set_axis_off()
    fig.tight_layout()
    return fig


def outline_figure(model: EdgeModel, title: str = ""):
    """A Figure of an edge model's material (holes included), in mm: what a suite's outline run
    got as its input."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4.5, 4.0))
    ax = fig.subplots()
    material = model.material
    for ring, fill in [(material.exterior, "#d9d9d9"), *[(r, "white") for r in material.interiors]]:
        xy = np.asarray(ring.coords) * 1e3
        ax.fill(xy[:, 0], xy[:, 1], color=fill, zorder=0)
        ax.plot(xy[:, 0], xy[:, 1], color="k", lw=1.0)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x_{model.frame} (mm)")
    ax.set_ylabel(f"y_{model.frame} (mm)")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig
