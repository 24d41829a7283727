"""The suite's report: ``report.json`` (counts, success per case, planner against simulation,
timings, software versions) and ``report.html``, one self-contained page with its plots.

A run *succeeds* when the planner found a grasp and the planar check held it. The confusion
matrix sets the planner's verdict of the executed grasp on the true outline (for a camera run,
the grasp carried to the true part; for a direct run, the planner's own) against the
simulation's: ``immobilizing_held``, ``immobilizing_escaped``, ``rejected_held``,
``rejected_escaped`` and their agreement ``rate``.
"""

from __future__ import annotations

import base64
import html
import io
import json
import platform
import statistics
from pathlib import Path

from drakegrasp.suites.runner import TIMINGS, read_rows

#: How many of the worst runs the page lists.
WORST_RUNS = 5


def _held(row) -> bool | None:
    sim = row.get("simulation")
    return None if not sim else sim.get("verdict") == "immobilized"


def _largest_displacement(row) -> float:
    sim = row.get("simulation") or {}
    values = [d.get("peak_displacement") for d in sim.get("disturbances", []) if d.get("peak_displacement") is not None]
    settle = (sim.get("settle") or {}).get("displacement")
    return max(values + ([settle] if settle is not None else []), default=float("inf") if sim.get("escaped_during") else 0.0)


def versions() -> dict:
    """The versions of drakegrasp, Python, numpy and Drake (as installed) that made the rows."""
    from importlib.metadata import PackageNotFoundError, version

    import numpy

    out = {"python": platform.python_version(), "numpy": numpy.__version__}
    for package in ("drakegrasp", "drake"):
        try:
            out[package] = version(package)
        except PackageNotFoundError:  # not installed as a distribution: left out
            pass
    return out


def build_report(spec, out_dir) -> dict:
    """Write ``report.json`` and ``report.html`` into ``out_dir`` from its rows; the report dict."""
    out = Path(out_dir)
    rows = read_rows(out)
    timings = {}
    if (out / TIMINGS).is_file():
        for line in (out / TIMINGS).read_text().splitlines():
            try:
                t = json.loads(line)
                timings[t["id"]] = t
            except (json.JSONDecodeError, KeyError):
                continue
    cases = []
    for c, case in enumerate(spec.cases):
        mine = [r for r in rows if r["case"] == c]
        held = [r for r in mine if _held(r)]
        cases.append({"case": c, "input": {k: v for k, v in case.items() if k not in ("settings",)},
                      "runs": len(mine), "failed": sum(r.get("error") is not None for r in mine),
                      "no_grasp": sum(r.get("error") is None and (r.get("plan") or {}).get("best") is None
                                      for r in mine),
                      "held": len(held), "success_rate": len(held) / len(mine) if mine else None})
    matrix = {"immobilizing_held": 0, "immobilizing_escaped": 0, "rejected_held": 0, "rejected_escaped": 0}
    for r in rows:
        held, planner = _held(r), r.get("planner_on_true_outline")
        if held is None or planner is None:
            continue
        key = ("immobilizing" if planner == "immobilizing" else "rejected") + ("_held" if held else "_escaped")
        matrix[key] += 1
    judged = sum(matrix.values())
    matrix["rate"] = (matrix["immobilizing_held"] + matrix["rejected_escaped"]) / judged if judged else None
    run_times = [t["run"] for t in timings.values() if "run" in t]
    report = {
        "name": spec.name, "seed": spec.seed, "verification": spec.verification,
        "counts": {"runs": len(rows), "failed": sum(r.get("error") is not None for r in rows),
                   "no_grasp": sum(c["no_grasp"] for c in cases), "held": sum(c["held"] for c in cases),
                   "escaped": sum(_held(r) is False for r in rows),
                   "not_checked": sum(r.get("error") is None and _held(r) is None and
                                      (r.get("plan") or {}).get("best") is not None for r in rows)},
        "cases": cases, "agreement": matrix,
        "timings_s": {"median_run": statistics.median(run_times) if run_times else None,
                      "total_run": sum(run_times)},
        "versions": versions(),
        "repeat_one": f"drakegrasp suite {spec.path} --out DIR --only RUN_ID",
    }
    (out / "report.json").write_text(json.dumps(report, indent=1))
    (out / "report.html").write_text(_page(report, rows))
    return report


def _png(figure) -> str:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=90)
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode()


def _figures(report: dict, rows: list[dict]) -> list[tuple[str, str]]:
    from matplotlib.figure import Figure

    out = []
    fig = Figure(figsize=(6, 3.2))
    ax = fig.subplots()
    labels = [f"{c['case']}: {next(iter(c['input'].values()))}" for c in report["cases"]]
    ax.bar(range(len(labels)), [c["success_rate"] or 0.0 for c in report["cases"]], color="#2ca02c")
    ax.set_xticks(range(len(labels)), labels, rotation=30, ha="right", fontsize=7)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate")
    ax.set_title("grasped and held, per case")
    fig.tight_layout()
    out.append(("Success rate per case", _png(fig)))
    points = [((r["plan"]["best"] or {}).get("quality"), _largest_displacement(r), _held(r)) for r in rows
              if r.get("simulation") and (r.get("plan") or {}).get("best")]
    fig = Figure(figsize=(6, 3.2))
    ax = fig.subplots()
    for held, colour, name in ((True, "#1f77b4", "held"), (False, "#d62728", "escaped")):
        xs = [q for q, d, h in points if h is held]
        ys = [min(d, 1.0) * 1e3 for q, d, h in points if h is held]
        ax.scatter(xs, ys, s=14, c=colour, label=name)
    ax.set_xlabel("Q_g of the planned grasp")
    ax.set_ylabel("largest displacement (mm, capped at 1 m)")
    ax.set_yscale("symlog", linthresh=0.01)
    ax.legend(fontsize=8)
    ax.set_title("displacement under the disturbances against Q_g")
    fig.tight_layout()
    out.append(("Displacement against Q_g", _png(fig)))
    m = report["agreement"]
    fig = Figure(figsize=(3.6, 3.0))
    ax = fig.subplots()
    grid = [[m["immobilizing_held"], m["immobilizing_escaped"]], [m["rejected_held"], m["rejected_escaped"]]]
    ax.imshow(grid, cmap="Greens")
    for i in range(2):
        for j in range(2):
            ax.text(j, i, str(grid[i][j]), ha="center", va="center")
    ax.set_xticks([0, 1], ["held", "escaped"])
    ax.set_yticks([0, 1], ["immobilizing", "rejected"])
    ax.set_title(f"planner vs simulation (rate {m['rate']:.2f})" if m["rate"] is not None else "planner vs simulation")
    fig.tight_layout()
    out.append(("Agreement", _png(fig)))
    return out


def _page(report: dict, rows: list[dict]) -> str:
    e = html.escape
    counts = "".join(f"<tr><th>{e(k)}</th><td>{v}</td></tr>" for k, v in report["counts"].items())
    rate = lambda c: "" if c["success_rate"] is None else f"{c['success_rate']:.2f}"  # noqa: E731
    cases = "".join(f"<tr><td>{c['case']}</td><td>{e(json.dumps(c['input']))}</td><td>{c['runs']}</td>"
                    f"<td>{c['held']}</td><td>{c['no_grasp']}</td><td>{c['failed']}</td><td>{rate(c)}</td></tr>"
                    for c in report["cases"])
    worst = sorted((r for r in rows if r.get("error") is None), key=_largest_displacement, reverse=True)[:WORST_RUNS]
    failed = [r for r in rows if r.get("error") is not None][:WORST_RUNS]
    worst_rows = "".join(
        f"<tr><td>{e(r['id'])}</td><td>{e(r['kind'])} {e(str(r['target']))}</td>"
        f"<td>{e(str((r.get('simulation') or {}).get('verdict', 'not checked')))}</td>"
        f"<td>{_largest_displacement(r) * 1e3:.3f}</td><td>{e(str(r.get('planner_on_true_outline')))}</td>"
        f"<td><code>{e(report['repeat_one'].replace('RUN_ID', r['id']))}</code></td></tr>" for r in worst)
    failed_rows = "".join(f"<tr><td>{e(r['id'])}</td><td>{e(r['error'])}</td></tr>" for r in failed)
    figures = "".join(f"<h2>{e(title)}</h2><img alt='{e(title)}' src='{src}'>" for title, src in _figures(report, rows))
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{e(report['name'])}</title>"
            "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
            "td,th{border:1px solid #ccc;padding:3px 8px;font-size:13px}</style></head><body>"
            f"<h1>Suite {e(report['name'])}</h1><p>seed {report['seed']}, verification {e(report['verification'])}, "
            f"versions {e(json.dumps(report['versions']))}</p>"
            f"<h2>Summary</h2><table>{counts}</table>"
            "<h2>Cases</h2><table><tr><th>case</th><th>input</th><th>runs</th><th>held</th><th>no grasp</th>"
            f"<th>failed</th><th>success</th></tr>{cases}</table>{figures}"
            "<h2>Worst runs</h2><table><tr><th>run</th><th>input</th><th>simulation</th><th>largest displacement (mm)"
            f"</th><th>planner on the true outline</th><th>repeat alone</th></tr>{worst_rows}</table>"
            f"<h2>Failed runs</h2><table>{failed_rows or '<tr><td>none</td></tr>'}</table></body></html>")
