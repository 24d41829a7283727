"""The suite's report: ``report.json`` (counts, success per case, planner against simulation,
success against each camera error, the worst runs, timings, software versions) and
``report.html``, one self-contained page with its plots and the worst runs' media.

A run *succeeds* when the planner found a grasp and the planar check held it. A run whose
simulation could not be carried out (its verdict ``not simulated``, with the reason) is counted
apart, neither held nor escaped: it says nothing of the grasp. Only the rows of the suite's own
runs count (a row left from an edited suite does not), each run once. The confusion
matrix sets the planner's verdict of the executed grasp on the true outline (for a camera run,
the grasp carried to the true part; for a direct run, the planner's own) against the
simulation's: ``immobilizing_held``, ``immobilizing_escaped``, ``rejected_held``,
``rejected_escaped`` and their agreement ``rate``.

``success_by_error`` bins each camera error's magnitude (:data:`ERROR_BINS` equal bins from 0 to
the largest drawn) over the part runs that drew it (their case gave it a standard deviation),
with the runs, the held ones and the rate per bin: how success falls with each error. Its first
bin is the baseline, the same for every error: the part runs whose case drew no camera error at
all (magnitude 0, ``error_free``).

The cases are described for people as one line each (:func:`describe_case`: the input, its
poses or count, the camera errors in mm, mrad and %, the settings), in ``report.json`` beside
the case's input as the suite gave it.

Media (:func:`drakegrasp.suites.media.make_media`, after the runs) are the worst runs
(:func:`worst_runs`) repeated with media on, in ``DIR/media/RUN_ID/``. The page embeds them: the images as data URIs, the
recording (Meshcat's static page) in an ``iframe`` ``srcdoc``, so that ``report.html`` stays one
file that can be mailed or archived alone (a linked file would be lost when the page is moved;
the price is about 2.3 MB per recording, most of it Meshcat's viewer, which the browser starts
only when the frame is scrolled into view). The same recording is also in ``DIR/media``.
"""

from __future__ import annotations

import base64
import hashlib
import html
import io
import json
import math
import platform
import statistics
from typing import Optional

from drakegrasp.suites.folder import MEDIA, REPORT_HTML, REPORT_JSON, SuiteFolder, claimed
from drakegrasp.suites.margins import margins_figure, margins_table
from drakegrasp.suites.spec import CAMERA_ERRORS, KINDS
from drakegrasp.verification.verdict import NOT_SIMULATED

#: How many of the worst runs the page lists.
WORST_RUNS = 5
#: Bins of each camera error's magnitude in ``success_by_error`` (equal widths from 0 to the
#: largest magnitude drawn).
ERROR_BINS = 4
#: The media files a run may have, and what the page calls them.
MEDIA_FILES = {"input.png": "image the planner got", "plan.png": "plan", "recording.html": "planar check"}
#: Order of the outcomes in :func:`worst_runs` (worst first).
WORST_ORDER = ("escaped", "no_grasp", "failed", "not_simulated", "not_checked", "held")
#: Size (CSS pixels) of a recording's frame on the page.
RECORDING_FRAME = (720, 420)
#: How people read a unit of the suite's (SI) numbers: the unit's name -> (factor, shown unit).
DISPLAY_UNITS = {"m": (1e3, "mm"), "rad": (1e3, "mrad"), "relative": (100.0, "%"), "grey levels": (1.0, "grey levels"),
                 "px": (1.0, "px")}
#: Short names of the camera errors (``camera_noise`` fields) and their units, as the cases table shows them.
NOISE_LABELS = {"pixel_sigma": ("pixel", "grey levels"), "blur_sigma": ("blur", "px"), "exposure": ("exposure", "relative"),
                "height_error": ("height", "m"), "xy_error": ("xy", "m"), "yaw_error": ("yaw", "rad"),
                "focal_error": ("focal", "relative")}
#: Short names of the planner settings and their units, as the cases table shows them.
SETTING_LABELS = {"spacing": ("spacing", "m"), "delta_g": ("delta_g", "m"), "finger_radius": ("finger radius", "m"),
                  "pixel_size": ("pixel", "m"), "fingers": ("fingers", None), "weights": ("weights", None)}
#: Significant digits of the numbers in the page's text.
TEXT_DIGITS = 3


def quantity(value, unit: Optional[str]) -> str:
    """``value`` (in ``unit``, SI) as people read it: ``0.0005, "m"`` -> ``"0.5 mm"``."""
    if unit is None or not isinstance(value, (int, float)):
        return str(value)
    factor, shown = DISPLAY_UNITS.get(unit, (1.0, unit))
    return f"{value * factor:.{TEXT_DIGITS}g} {shown}"


def describe_case(case: dict) -> str:
    """One line for a suite case (as the suite file gives it): ``part part1, 4 poses; camera
    errors (sigma): xy 2 mm, yaw 10 mrad; spacing 0.8 mm``."""
    kind = next((k for k in KINDS if k in case), None)
    if kind is None:
        return ", ".join(f"{k} {v}" for k, v in case.items())
    target = case[kind]
    if kind == "shapes":
        text = f"shapes {target.get('generator')} x {target.get('count', 1)}"
    else:
        text = f"{kind} {target}"
    if kind == "part":
        poses = case.get("poses", 1)
        text += f", {poses} pose{'s' if poses != 1 else ''}"
    if "pixel_size" in case:
        text += f", pixel {quantity(case['pixel_size'], 'm')}"
    if "units" in case:
        text += f" in {case['units']}"
    parts = [text]
    noise = {k: v for k, v in (case.get("camera_noise") or {}).items() if v}
    if kind == "part":
        parts.append("camera errors (sigma): " + ", ".join(f"{NOISE_LABELS[k][0]} {quantity(v, NOISE_LABELS[k][1])}"
                                                           for k, v in noise.items() if k in NOISE_LABELS)
                     if noise else "no camera error")
    settings = case.get("settings") or {}
    if settings:
        parts.append(", ".join(("touches " + ("on" if v else "off")) if k == "touch" else
                               f"{SETTING_LABELS.get(k, (k, None))[0]} {quantity(v, SETTING_LABELS.get(k, (k, None))[1])}"
                               for k, v in settings.items()))
    return "; ".join(parts)


def _held(row) -> bool | None:
    """Whether the simulation held the part; None without a simulation or when it could not be
    carried out (``not simulated``)."""
    sim = row.get("simulation")
    if not isinstance(sim, dict) or not sim or sim.get("verdict") == NOT_SIMULATED:
        return None
    return sim.get("verdict") == "immobilized"


def _not_simulated(row) -> bool:
    sim = row.get("simulation")
    return row.get("error") is None and isinstance(sim, dict) and sim.get("verdict") == NOT_SIMULATED


def _largest_displacement(row) -> float:
    sim = row.get("simulation") or {}
    loads = sim.get("disturbances", sim.get("phases", []))  # the planar check's, or the full check's
    values = [d.get("peak_displacement") for d in loads if d.get("peak_displacement") is not None]
    settle = (sim.get("settle") or {}).get("displacement")
    return max(values + ([settle] if settle is not None else []), default=float("inf") if sim.get("escaped_during") else 0.0)


def outcome(row) -> str:
    """``failed`` (an error), ``no_grasp``, ``held``, ``escaped``, ``not_simulated`` (the
    simulation could not be carried out) or ``not_checked`` (a grasp and no simulation:
    ``verification: none``)."""
    if row.get("error") is not None:
        return "failed"
    if (row.get("plan") or {}).get("best") is None:
        return "no_grasp"
    if _not_simulated(row):
        return "not_simulated"
    held = _held(row)
    return "not_checked" if held is None else ("held" if held else "escaped")


def worst_runs(rows: list[dict], count: int) -> list[dict]:
    """The ``count`` worst rows: escaped first, then without a grasp, failed, not simulated, not
    checked, held (:data:`WORST_ORDER`); within each, the largest displacement first, then by id."""
    rank = {name: i for i, name in enumerate(WORST_ORDER)}
    key = lambda r: (rank[outcome(r)], -_largest_displacement(r), r["id"])  # noqa: E731
    return sorted(rows, key=key)[:max(count, 0)]


def _error_free(row) -> bool:
    """A part run whose case drew no camera error at all (every ``camera_noise`` sigma 0)."""
    return "camera_errors" in row and not any(v > 0 for v in (row.get("camera_noise") or {}).values())


def success_by_error(rows: list[dict], bins: int = ERROR_BINS) -> dict:
    """Per camera error (:data:`~drakegrasp.suites.spec.CAMERA_ERRORS`) that some run drew:
    ``{"unit", "bins": [{bin_low, bin_high, n, held, rate, error_free}]}`` (units of the error;
    ``rate`` None for an empty bin). The first bin is the baseline (``error_free``, magnitude 0):
    the runs that drew no camera error at all, the same for every error; the others bin the runs
    that drew this one by its magnitude (``bin_high`` of the last included)."""
    baseline = [_held(r) is True for r in rows if _error_free(r)]
    out = {}
    for name, (sigma, unit) in CAMERA_ERRORS.items():
        drawn = [(abs(r["camera_errors"][name]), _held(r) is True) for r in rows
                 if name in (r.get("camera_errors") or {}) and (r.get("camera_noise") or {}).get(sigma, 0.0) > 0]
        if not drawn:
            continue
        top = max(v for v, _ in drawn)
        k = bins if top > 0 else 1
        width = top / k
        table = [{"bin_low": i * width, "bin_high": top if i == k - 1 else (i + 1) * width, "n": 0, "held": 0,
                  "error_free": False} for i in range(k)]
        for value, held in drawn:
            b = table[min(int(value / width), k - 1) if width > 0 else 0]
            b["n"] += 1
            b["held"] += held
        table.insert(0, {"bin_low": 0.0, "bin_high": 0.0, "n": len(baseline), "held": sum(baseline),
                         "error_free": True})
        for b in table:
            b["rate"] = b["held"] / b["n"] if b["n"] else None
        out[name] = {"unit": unit, "bins": table}
    return out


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


def row_digest(row: dict) -> str:
    """A digest of a row as the runner writes it (sorted keys): which row media were made for."""
    return hashlib.sha256(json.dumps(row, sort_keys=True).encode()).hexdigest()


def suite_rows(spec, folder: SuiteFolder) -> list[dict]:
    """The rows of the suite's own runs, each run once (its last complete row)."""
    ids = {r.id for r in spec.runs}
    return [r for r in folder.rows() if r["id"] in ids]


def build_report(spec, folder, media: bool = True) -> dict:
    """Write ``report.json`` and ``report.html`` into the suite's folder (a :class:`SuiteFolder`,
    or its path) from its rows (and, with ``media``, the worst runs' media that
    :func:`drakegrasp.suites.media.make_media` wrote); the report dict."""
    with claimed(spec, folder) as folder:
        return _build_report(spec, folder, media)


def _build_report(spec, folder: SuiteFolder, media: bool) -> dict:
    rows = suite_rows(spec, folder)
    timings = folder.timings()
    cases = []
    for c, case in enumerate(spec.cases):
        mine = [r for r in rows if r.get("case") == c]
        held = [r for r in mine if _held(r)]
        cases.append({"case": c, "input": {k: v for k, v in case.items() if k not in ("settings",)},
                      "description": describe_case(case),
                      "runs": len(mine), "failed": sum(r.get("error") is not None for r in mine),
                      "no_grasp": sum(r.get("error") is None and (r.get("plan") or {}).get("best") is None
                                      for r in mine),
                      "not_simulated": sum(outcome(r) == "not_simulated" for r in mine),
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
    run_times = [t["run"] for t in timings.values() if isinstance(t.get("run"), (int, float))]
    repeat = f"drakegrasp suite {spec.path} --out DIR --only RUN_ID"
    worst = []
    for r in worst_runs(rows, max(WORST_RUNS, spec.media if media else 0)):
        manifest = folder.media_manifest(r["id"]) if media else None
        fresh = manifest is not None and manifest.get("row_digest") == row_digest(r)
        d = _largest_displacement(r)
        worst.append({"id": r["id"], "outcome": outcome(r), "largest_displacement": d if math.isfinite(d) else None,
                      "repeat": repeat.replace("RUN_ID", r["id"]),
                      "media": None if not fresh else {
                          "files": {name: f"{MEDIA}/{r['id']}/{name}" for name in manifest["files"]},
                          "reproduced": manifest["reproduced"], "error": manifest.get("error"),
                          "seconds": manifest["seconds"]}})
    media_times = [w["media"]["seconds"] for w in worst if w["media"]]
    report = {
        "name": spec.name, "seed": spec.seed, "verification": spec.verification,
        "counts": {"runs": len(rows), "failed": sum(r.get("error") is not None for r in rows),
                   "no_grasp": sum(c["no_grasp"] for c in cases), "held": sum(c["held"] for c in cases),
                   "escaped": sum(_held(r) is False for r in rows),
                   "not_simulated": sum(outcome(r) == "not_simulated" for r in rows),
                   "not_checked": sum(outcome(r) == "not_checked" for r in rows)},
        "cases": cases, "agreement": matrix, "success_by_error": success_by_error(rows),
        "margins": margins_table(rows),
        "worst_runs": worst,
        "timings_s": {"median_run": statistics.median(run_times) if run_times else None,
                      "total_run": sum(run_times), "media_runs": len(media_times), "total_media": sum(media_times)},
        "versions": versions(),
        "repeat_one": repeat,
    }
    folder.replace(REPORT_JSON, json.dumps(report, indent=1))
    folder.replace(REPORT_HTML, _page(report, rows, folder))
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
    labels = [f"{c['case']}: {_short(c)}" for c in report["cases"]]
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
    if report["success_by_error"]:
        out.append(("Success against each camera error", _png(_error_figure(report["success_by_error"]))))
    if report["margins"]:
        out.append(("Holding margins per part", _png(margins_figure(rows))))
    return out


def _short(case: dict) -> str:
    """A case's input in a few words (the bar chart's label): its description's first part."""
    return case.get("description", "").split(";")[0] or str(next(iter(case["input"].values()), ""))


def _bin_label(b: dict, unit: str) -> str:
    if b.get("error_free"):
        return "none"
    factor, _ = DISPLAY_UNITS.get(unit, (1.0, unit))
    return f"{b['bin_low'] * factor:.2g}-{b['bin_high'] * factor:.2g}"


def _error_figure(by_error: dict):
    """One panel per camera error: the success rate per bin of its magnitude (the first bar, grey:
    the runs without camera error), runs per bin above each bar."""
    from matplotlib.figure import Figure

    names = list(by_error)
    columns = min(len(names), 4)
    lines = -(-len(names) // columns)
    fig = Figure(figsize=(2.8 * columns, 2.4 * lines + 0.4), layout="constrained")
    axes = fig.subplots(lines, columns, squeeze=False)
    for ax in axes.flat[len(names):]:
        ax.set_axis_off()
    for ax, name in zip(axes.flat, names):
        bins, unit = by_error[name]["bins"], by_error[name]["unit"]
        for i, b in enumerate(bins):
            if b["n"]:
                ax.bar(i, b["rate"], width=0.8, color="#999999" if b.get("error_free") else "#2ca02c")
            ax.text(i, (b["rate"] or 0.0) + 0.03, f"n={b['n']}", ha="center", fontsize=7)
        ax.set_xticks(range(len(bins)), [_bin_label(b, unit) for b in bins], rotation=30, ha="right", fontsize=6)
        ax.set_xlim(-0.6, len(bins) - 0.4)
        ax.set_ylim(0, 1.15)
        ax.set_xlabel(f"|{name}| ({DISPLAY_UNITS.get(unit, (1.0, unit))[1]})", fontsize=8)
        ax.set_ylabel("success rate", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle("success against each camera error's magnitude (grey: the runs without camera error)", fontsize=10)
    return fig


def _mm(displacement: Optional[float]) -> str:
    """A displacement (m) in mm for the page; None (escaped before any was measured) as such."""
    return "(escaped at once)" if displacement is None else f"{displacement * 1e3:.3f}"


def _data_uri(data: bytes, mime: str) -> str:
    return f"data:{mime};base64," + base64.b64encode(data).decode()


def _media_section(report: dict, folder: SuiteFolder) -> str:
    e = html.escape
    parts = []
    for w in report["worst_runs"]:
        m = w["media"]
        if m is None:
            continue
        files = {name: folder.read_media(w["id"], name) for name in m["files"]}
        files = {name: data for name, data in files.items() if data is not None}
        note = "" if m["reproduced"] else " <b>(the repeat did not give the same row)</b>"
        error = f"<p>error: {e(m['error'])}</p>" if m.get("error") else ""
        images = "".join(f"<figure><img class='media' alt='{e(MEDIA_FILES[name])} of {e(w['id'])}' "
                          f"src='{_data_uri(files[name], 'image/png')}'><figcaption>{e(MEDIA_FILES[name])}"
                          "</figcaption></figure>" for name in ("input.png", "plan.png") if name in files)
        recording = ""
        check = f"{report.get('verification', 'planar')} check"
        if "recording.html" in files:
            width, height = RECORDING_FRAME
            recording = (f"<figure><iframe class='recording' title='{e(check)} of {e(w['id'])}' loading='lazy' "
                         f"width='{width}' height='{height}' "
                         f"srcdoc=\"{e(files['recording.html'].decode(errors='replace'), quote=True)}\"></iframe>"
                         f"<figcaption>{e(check)} (Meshcat recording: press play in its controls; also "
                         f"<code>{e(m['files']['recording.html'])}</code>)</figcaption></figure>")
        parts.append(f"<section id='media-{e(w['id'])}'><h3>{e(w['id'])}: {e(w['outcome'])}, largest displacement "
                     f"{_mm(w['largest_displacement'])} mm{note}</h3>{error}<p><code>{e(w['repeat'])}</code></p>"
                     f"<div class='media'>{images}</div>{recording}</section>")
    return "".join(parts)


def _page(report: dict, rows: list[dict], folder: SuiteFolder) -> str:
    e = html.escape
    counts = "".join(f"<tr><th>{e(k)}</th><td>{v}</td></tr>" for k, v in report["counts"].items())
    rate = lambda c: "" if c["success_rate"] is None else f"{c['success_rate']:.2f}"  # noqa: E731
    cases = "".join(f"<tr><td>{c['case']}</td><td>{e(c['description'])}</td><td>{c['runs']}</td>"
                    f"<td>{c['held']}</td><td>{c['no_grasp']}</td><td>{c['not_simulated']}</td><td>{c['failed']}</td>"
                    f"<td>{rate(c)}</td></tr>" for c in report["cases"])
    by_id = {r["id"]: r for r in rows}
    link = lambda w: f"<a href='#media-{e(w['id'])}'>below</a>" if w["media"] else ""  # noqa: E731
    failed = [r for r in rows if r.get("error") is not None][:WORST_RUNS]
    worst_rows = "".join(
        f"<tr><td>{e(w['id'])}</td><td>{e(by_id[w['id']]['kind'])} {e(str(by_id[w['id']]['target']))}</td>"
        f"<td>{e(w['outcome'])}</td><td>{_mm(w['largest_displacement'])}</td>"
        f"<td>{e(str(by_id[w['id']].get('planner_on_true_outline')))}</td>"
        f"<td>{link(w)}</td>"
        f"<td><code>{e(w['repeat'])}</code></td></tr>" for w in report["worst_runs"][:WORST_RUNS])
    failed_rows = "".join(f"<tr><td>{e(r['id'])}</td><td>{e(r['error'])}</td></tr>" for r in failed)
    figures = "".join(f"<h2>{e(title)}</h2><img class='plot' alt='{e(title)}' src='{src}'>"
                      for title, src in _figures(report, rows))
    if not report["success_by_error"]:
        figures += "<h2>Success against each camera error</h2><p>No run drew a camera error.</p>"
    media = _media_section(report, folder)
    t = report["timings_s"]
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{e(report['name'])}</title>"
            "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
            "td,th{border:1px solid #ccc;padding:3px 8px;font-size:13px}div.media{display:flex;flex-wrap:wrap}"
            "img.media{max-width:640px;max-height:480px}iframe.recording{border:1px solid #ccc}</style></head><body>"
            f"<h1>Suite {e(report['name'])}</h1><p>seed {report['seed']}, verification {e(report['verification'])}, "
            f"versions: {e(', '.join(f'{k} {v}' for k, v in report['versions'].items()))}</p>"
            f"<h2>Summary</h2><table>{counts}</table>"
            f"<p>runs {t['total_run']:.1f} s in all (median {t['median_run'] or 0.0:.2f} s); media of "
            f"{t['media_runs']} runs {t['total_media']:.1f} s</p>"
            "<h2>Cases</h2><table><tr><th>case</th><th>input</th><th>runs</th><th>held</th><th>no grasp</th>"
            f"<th>not simulated</th><th>failed</th><th>success</th></tr>{cases}</table>{figures}"
            "<h2>Worst runs</h2><table><tr><th>run</th><th>input</th><th>outcome</th><th>largest displacement (mm)"
            f"</th><th>planner on the true outline</th><th>media</th><th>repeat alone</th></tr>{worst_rows}</table>"
            f"<h2>Failed runs</h2><table>{failed_rows or '<tr><td>none</td></tr>'}</table>"
            f"<h2>Media of the worst runs</h2>{media or '<p>none (media off, or no run)</p>'}</body></html>")
