"""The suite's margins table and figure (drakegrasp.suites.margins), on rows as the full check writes them."""

from __future__ import annotations

import math

import pytest

from drakegrasp.suites.margins import FAMILIES, margins_figure, margins_table

UNITS = {"in_plane_force": "g", "torque": "m g r_g", "vertical_force": "g", "tilting_moment": "m g r_g",
         "shake": "g"}
CEILING = 25.0


def family(capacity, above=False):
    return {"capacity": capacity, "unit": "g", "ceiling": CEILING, "above_ceiling": above,
            "failed_because": None if capacity is None else "force 0 deg at 1 g: displacement 2.1 mm (> 2 mm)",
            "nominal": 0.255, "ramps": []}


def row(part, capacities: dict):
    margins = {f: family(None, above=True) if capacities.get(f, 5.0) == "above" else family(capacities.get(f, 5.0))
               for f in FAMILIES}
    for f in FAMILIES:
        margins[f]["unit"] = UNITS[f]
    return {"id": f"{part}-x", "target": part, "kind": "part", "simulation": {"verdict": "immobilized",
                                                                              "margins": margins}}


ROWS = [row("part1", {"in_plane_force": 7.0, "vertical_force": "above"}),
        row("part1", {"in_plane_force": 9.0, "vertical_force": 22.0}),
        row("part1", {"in_plane_force": 3.0, "vertical_force": "above"}),
        row("part3", {"in_plane_force": 2.0, "torque": 1.5}),
        row("part3", {"in_plane_force": 4.0, "torque": 0.5}),
        {"id": "planar-1", "target": "square-1", "kind": "example", "simulation": {"verdict": "immobilized"}},
        {"id": "broken", "target": "part2", "kind": "part", "error": "RuntimeError: no", "simulation": None}]


def test_the_table_gives_per_part_the_median_and_the_least_of_each_family():
    table = margins_table(ROWS)
    assert [t["part"] for t in table] == ["part1", "part3"]  # rows without margins are left out
    part1, part3 = table
    assert part1["runs"] == 3 and part3["runs"] == 2
    plane = part1["families"]["in_plane_force"]
    assert (plane["median"], plane["least"], plane["measured"], plane["above_ceiling"]) == (7.0, 3.0, 3, 0)
    assert plane["unit"] == "g" and plane["nominal"] == pytest.approx(0.255) and plane["ceiling"] == CEILING
    # an even count: the lower middle value, a capacity one run had
    assert part3["families"]["in_plane_force"]["median"] == 2.0
    assert part3["families"]["torque"]["least"] == 0.5 and part3["families"]["torque"]["unit"] == "m g r_g"


def test_a_capacity_above_the_ceiling_counts_as_larger_than_every_measured_one():
    vertical = margins_table(ROWS)[0]["families"]["vertical_force"]
    # 22 g, above, above: the median lies above the ceiling, the least is the one failure
    assert vertical["median"] is None and vertical["median_above_ceiling"]
    assert vertical["least"] == 22.0 and not vertical["least_above_ceiling"]
    assert vertical["above_ceiling"] == 2 and vertical["measured"] == 3
    all_above = margins_table([row("part2", {"shake": "above"})])[0]["families"]["shake"]
    assert all_above["least"] is None and all_above["least_above_ceiling"]


def test_margins_that_were_not_measured_give_no_figure_values():
    unmeasured = row("part2", {})
    for f in FAMILIES:
        unmeasured["simulation"]["margins"][f].update(capacity=None, above_ceiling=False, not_measured="off")
    s = margins_table([unmeasured])[0]["families"]["torque"]
    assert s["measured"] == 0 and s["median"] is None and s["least"] is None and not s["median_above_ceiling"]


def test_the_figure_draws_each_median_the_least_and_the_nominal_load():
    fig = margins_figure(ROWS)
    ax = fig.axes[0]
    bars = [p for p in ax.patches]
    assert len(bars) == 2 * len(FAMILIES)  # two parts, every family measured
    heights = sorted(round(b.get_height(), 6) for b in bars)
    # part1: 7 (plane), 5, above (drawn at the ceiling), 5, 5; part3: 2 (lower middle of 2, 4), 0.5, 5, 5, 5
    assert heights == sorted([7.0, 5.0, CEILING, 5.0, 5.0, 2.0, 0.5, 5.0, 5.0, 5.0])
    hatched = [b for b in bars if b.get_hatch()]
    assert len(hatched) == 1 and hatched[0].get_height() == CEILING
    assert ax.get_yscale() == "log"
    nominal = [c for c in ax.collections if c.get_label() == "nominal load"]
    assert nominal and math.isclose(nominal[0].get_segments()[0][0][1], 0.255)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert sorted(labels) == ["nominal load", "part1", "part3"]
