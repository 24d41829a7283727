"""The holding margins of a suite's full checks: per part, the median and the least capacity of each
load family over its runs (:func:`margins_table`), and their figure (:func:`margins_figure`).

A row's margins are ``row["simulation"]["margins"]`` as the full check writes them
(``drakegrasp.verification.full.FullVerdict.margins``): per family a ``capacity`` (a number, or
None where the ramp reached its ``ceiling`` without failing, ``above_ceiling``, or where the
margins were not measured), its ``unit`` (g, or m g r_g for the moments) and the ``nominal``
load. A capacity above the ceiling counts as larger than every measured one: the median and the
least are then only known to lie above the ceiling (``*_above_ceiling``). Pure: no Drake.
"""

from __future__ import annotations

import math
import statistics
from typing import Optional

#: The families in the order they are shown, as the full check names them.
FAMILIES = ("in_plane_force", "torque", "vertical_force", "tilting_moment", "shake")
#: Labels of the families in the figure.
FAMILY_LABELS = {"in_plane_force": "in-plane force", "torque": "torque", "vertical_force": "vertical force",
                 "tilting_moment": "tilting moment", "shake": "shake"}


def _margins(row: dict) -> Optional[dict]:
    simulation = row.get("simulation")
    margins = simulation.get("margins") if isinstance(simulation, dict) else None
    return margins if isinstance(margins, dict) else None


def _summary(entries: list[dict]) -> dict:
    """Median and least of one family's entries (above the ceiling: +inf), and what they rest on."""
    values = []
    for e in entries:
        if e.get("capacity") is not None:
            values.append(float(e["capacity"]))
        elif e.get("above_ceiling"):
            values.append(math.inf)
    first = entries[0]
    out = {"unit": first.get("unit"), "nominal": first.get("nominal"), "ceiling": first.get("ceiling"),
           "measured": len(values), "above_ceiling": sum(1 for v in values if math.isinf(v)),
           "median": None, "least": None, "median_above_ceiling": False, "least_above_ceiling": False}
    if values:
        median, least = statistics.median_low(sorted(values)), min(values)
        out["median_above_ceiling"], out["least_above_ceiling"] = math.isinf(median), math.isinf(least)
        out["median"] = None if math.isinf(median) else median
        out["least"] = None if math.isinf(least) else least
    return out


def margins_table(rows: list[dict]) -> list[dict]:
    """Per part (``row["target"]``, in the order the rows first name it) with margins in at least
    one row: ``{"part", "runs" (rows with margins), "families": {family: {"unit", "nominal",
    "ceiling", "measured" (runs with a capacity or above the ceiling), "above_ceiling" (runs),
    "median", "least" (None where not known: above the ceiling, or none measured),
    "median_above_ceiling", "least_above_ceiling"}}}``. The median of an even count is the lower
    middle value (a capacity some run had)."""
    by_part: dict[str, list[dict]] = {}
    for row in rows:
        margins = _margins(row)
        if margins is not None:
            by_part.setdefault(str(row.get("target")), []).append(margins)
    table = []
    for part, runs in by_part.items():
        families = {}
        for family in FAMILIES:
            entries = [m[family] for m in runs if isinstance(m.get(family), dict)]
            if entries:
                families[family] = _summary(entries)
        table.append({"part": part, "runs": len(runs), "families": families})
    return table


def margins_figure(rows: list[dict]):
    """Capacities per part and family (bars at the median, a line down to the least; a bar above
    its ceiling drawn to the ceiling, hatched), each family's nominal load marked; log scale, in g
    (moments in m g r_g). A matplotlib ``Figure``."""
    from matplotlib.figure import Figure

    table = margins_table(rows)
    fig = Figure(figsize=(7.5, 3.6))
    ax = fig.subplots()
    n = max(len(table), 1)
    width = 0.8 / n
    nominal_drawn = False
    for k, entry in enumerate(table):
        labelled = False
        for j, family in enumerate(FAMILIES):
            s = entry["families"].get(family)
            if s is None or not s["measured"]:
                continue
            x = j - 0.4 + (k + 0.5) * width
            above = s["median_above_ceiling"]
            height = s["ceiling"] if above else s["median"]
            ax.bar(x, height, width * 0.9, color=f"C{k}", hatch="//" if above else None,
                   label=None if labelled else entry["part"])
            labelled = True
            low = s["ceiling"] if s["least_above_ceiling"] else s["least"]
            if low is not None and low < height:
                ax.vlines(x, low, height, colors="black", linewidth=1.0)
                ax.plot([x], [low], marker="_", color="black", markersize=8)
            ax.hlines(s["nominal"], j - 0.45, j + 0.45, colors="#d62728", linestyles="dashed", linewidth=1.0,
                      label=None if nominal_drawn else "nominal load")
            nominal_drawn = True
    if table:
        ax.legend(fontsize=8)
    ax.set_xticks(range(len(FAMILIES)), [FAMILY_LABELS[f] for f in FAMILIES], fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("capacity (g; moments in m g r_g)")
    ax.set_title("holding margins: median per part, line to the least; hatched: above the ceiling")
    fig.tight_layout()
    return fig
