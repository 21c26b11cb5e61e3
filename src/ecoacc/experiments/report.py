"""One self-contained HTML report of a sweep, a comparison or a paper-experiment folder.

:func:`build_report` writes ``DIR/report.html``: tables and every figure embedded as a base64
PNG, no external file, script or style sheet, so it opens from disk without a server.

- a **sweep** folder (``sweep.json``, :mod:`ecoacc.experiments.sweep`): the per-configuration
  table, a wheel-energy vs travel-time scatter (drawn here), the runs and the errors;
- a **compare** folder (``compare.json`` and per-run folders with ``summary.json``,
  :func:`ecoacc.experiments.runs.compare`): the controller table, the runs and their figures;
- any other folder: every ``*.json`` object's scalar fields and every ``*.png`` (two levels deep),
  e.g. the output of :func:`ecoacc.experiments.paper.run_experiment`.

Numbers are shown at their precision (:func:`format_value`: energies in kWh to 3 decimals,
times to 0.1 s, percentages to 0.1 %, lists element by element) under readable column names
with units (:func:`column_label`); figures carry sentences as captions (:func:`figure_caption`).

A run folder (``trace.csv`` beside ``summary.json``, at the top or one level down, the first
:data:`MAX_TRIP_VIEWS`) also gets the interactive trip view (:mod:`ecoacc.plotting.interactive`:
zoom, hover with speed, torque and signal state), its JavaScript embedded in the page; without
plotly (the optional ``report`` extra) the report says how to get it instead.
"""

from __future__ import annotations

import base64
import csv
import html
import json
import math
import warnings
from collections.abc import Sequence
from pathlib import Path

from ecoacc import __version__
from ecoacc.errors import ConfigError
from ecoacc.io import atomic_write_text
from ecoacc.plotting.base import new_figure, png_bytes

REPORT_NAME = "report.html"
MAX_RUN_ROWS = 500  # rows of the per-run table (the CSV next to the report has them all)
MAX_DEPTH = 2  # folder levels searched for figures and JSON
REPORT_DPI = 100  # [dot/in] the embedded scatter plot
RUN_COLUMNS = (
    "key",
    "status",
    "controller",
    "traffic",
    "lambda",
    "seed",
    "completed",
    "travel_time_s",
    "wheel_energy_kwh",
    "wheel_energy_kwh_at_equal_final_speed",
    "fuel_equiv_g",
    "stops",
    "red_light_violations",
    "collisions",
)
MAX_TRIP_VIEWS = 4  # run folders that get an interactive trip view
# column -> readable name with unit (unknown columns: column_label's rule)
COLUMN_LABELS = {
    "key": "run", "run": "run", "status": "status", "controller": "controller", "traffic": "traffic",
    "lambda": "lambda [-]", "seed": "seed", "runs": "runs", "completed": "completed",
    "travel_time_s": "travel time [s]", "time_s": "travel time [s]",
    "wheel_energy_kwh": "positive wheel energy [kWh]",
    "wheel_energy_kwh_at_equal_final_speed": "wheel energy at equal final speed [kWh]",
    "energy_kwh": "wheel energy at equal final speed [kWh]",
    "energy_kwh_vs_acc_only_pct": "energy vs ACC-only [%]",
    "energy_kwh_vs_acc_only_pct_range": "energy vs ACC-only, seed range [%]",
    "time_s_vs_acc_only_pct": "time vs ACC-only [%]",
    "time_s_vs_acc_only_pct_range": "time vs ACC-only, seed range [%]",
    "stops": "stops", "stops_vs_acc_only_pct": "stops vs ACC-only [%]",
    "stops_vs_acc_only_pct_range": "stops vs ACC-only, seed range [%]",
    "red_light_violations": "red-light violations", "collisions": "collisions", "min_gap_m": "smallest gap [m]",
    "fallback_steps": "fallback steps", "bound_energy_kwh": "clairvoyant bound [kWh]",
    "gap_to_bound_pct": "gap to the bound [%]", "fuel_equiv_g": "equivalent fuel [g]",
}
# unit suffix -> (unit shown, decimals): the precision of each kind of number
UNIT_PRECISION = (("_kwh", "kWh", 3), ("_pct", "%", 1), ("_ms", "ms", 2), ("_mps2", "m/s^2", 2),
                  ("_mps", "m/s", 2), ("_s", "s", 1), ("_m", "m", 1), ("_g", "g", 1), ("_nm", "N m", 0))
KEY_UNITS = {"wheel_energy_kwh_at_equal_final_speed": ("kWh", 3)}  # keys whose unit is not their suffix
SIGNED_MARK = "_vs_"  # relative differences are shown with their sign
# figure file name -> caption (a sentence; {where} names the run folder)
FIGURE_CAPTIONS = {
    "trip.png": "The trip{where}: time-space diagram (time across, distance up) with the red and yellow "
                "periods at each stop line, the ego's trajectory in black and the other vehicles on its "
                "lane in grey; below, the speed over distance with the speed limit and the stop lines.",
    "torque.png": "The wheel torque applied over time{where}.",
    "compare.png": "The controllers compared: wheel energy at equal final speed against travel time, one "
                   "marker per run; right, every controller's trajectory on the first seed with its red periods.",
    "speed_time.png": "Speed and travel time over distance{where}, with the red periods at each stop line.",
    "plan.png": "The plan{where}: time-space diagram with the crossing windows, and its speed over distance.",
}
STYLE = """body{font-family:sans-serif;margin:2em;max-width:1200px}
table{border-collapse:collapse;margin:1em 0;
font-size:13px}td,th{border:1px solid #ccc;padding:3px 6px;text-align:right}th{background:#eee}
td:first-child,th:first-child{text-align:left}
img{max-width:100%;border:1px solid #ddd;margin:.5em 0}
.err{color:#b00}pre{background:#f6f6f6;padding:.5em;overflow:auto;font-size:12px}"""


def _unit(key: str) -> tuple[str, int] | None:
    base = key[: -len("_range")] if key.endswith("_range") else key
    if base in KEY_UNITS:
        return KEY_UNITS[base]
    for suffix, unit, decimals in UNIT_PRECISION:
        if base.endswith(suffix):
            return unit, decimals
    return None


def format_value(key: str, x) -> str:
    """``x`` (a value of column ``key``) at its precision: the unit suffix of ``key`` decides the
    decimals (:data:`UNIT_PRECISION`), relative differences (``*_vs_*``) carry a sign, lists are
    formatted element by element; other floats get 4 significant digits."""
    if x is None:
        return ""
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, list | tuple):
        return "[" + ", ".join(format_value(key, v) for v in x) + "]"
    if isinstance(x, float):
        if not math.isfinite(x):
            return str(x)
        unit = _unit(key)
        if unit is None:
            return f"{x:.4g}"
        sign = "+" if SIGNED_MARK in key else ""
        return f"{x:{sign}.{unit[1]}f}"
    return str(x)


_fmt = format_value  # the tables' formatter


def column_label(key: str) -> str:
    """A column's readable name with its unit (:data:`COLUMN_LABELS`, else the key's words and
    the unit of its suffix)."""
    if key in COLUMN_LABELS:
        return COLUMN_LABELS[key]
    unit = _unit(key)
    words = key
    if unit is not None:
        for suffix, _, _ in UNIT_PRECISION:
            if key.endswith(suffix):
                words = key[: -len(suffix)]
                break
    words = words.replace("_", " ")
    return f"{words} [{unit[0]}]" if unit is not None else words


def _table(rows: Sequence[dict], columns: Sequence[str] | None = None) -> str:
    if not rows:
        return "<p>(none)</p>"
    cols = list(columns) if columns else list(dict.fromkeys(k for r in rows for k in r))
    head = "".join(f"<th>{html.escape(column_label(c))}</th>" for c in cols)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(format_value(c, r.get(c)))}</td>" for c in cols) + "</tr>"
        for r in rows
    )
    return f"<table><tr>{head}</tr>{body}</table>"


def _field_table(d: dict) -> str:
    """A mapping's scalar fields as (field, value) rows, each value at its field's precision."""
    rows = "".join(f"<tr><td>{html.escape(column_label(k))}</td><td>{html.escape(format_value(k, v))}</td></tr>"
                   for k, v in d.items())
    return f"<table><tr><th>field</th><th>value</th></tr>{rows}</table>" if d else "<p>(none)</p>"


def figure_caption(rel: Path) -> str:
    """The caption of a figure at ``rel`` (relative to the report folder): a sentence."""
    where = f" of {rel.parent.as_posix().replace('_', ' ')}" if rel.parent != Path(".") else ""
    text = FIGURE_CAPTIONS.get(rel.name)
    if text is not None:
        return text.format(where=where)
    return f"Figure {rel.stem.replace('_', ' ')}{where}."


def _img(png: bytes, alt: str) -> str:
    return (
        f'<figure><img alt="{html.escape(alt)}" '
        f'src="data:image/png;base64,{base64.b64encode(png).decode()}">'
        f"<figcaption>{html.escape(alt)}</figcaption></figure>"
    )


def _own_files(root: Path, pattern: str, max_depth: int = MAX_DEPTH) -> list[Path]:
    """Regular files matching ``pattern`` up to ``max_depth`` folders below ``root`` that really
    lie inside it: no symlink (to a file or through a folder) is followed out of the folder."""
    base = root.resolve()
    out = []
    for depth in range(max_depth + 1):
        for p in sorted(root.glob("/".join(["*"] * depth + [pattern]))):
            rel = p.relative_to(root)
            parts = [root.joinpath(*rel.parts[: i + 1]) for i in range(len(rel.parts))]
            if any(q.is_symlink() for q in parts) or not p.is_file():
                continue
            if p.resolve().is_relative_to(base):
                out.append(p)
    return out


def _read_json(path: Path) -> object | None:
    """A JSON file's content, ``None`` (with a warning naming it) if it cannot be read."""
    try:
        return json.loads(path.read_text("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        warnings.warn(f"report: skipped {path} ({type(exc).__name__}: {exc})", stacklevel=2)
        return None


FIGURE_ORDER = ("compare.png", "trip.png")  # shown first, in this order, at every level


def _pngs(root: Path) -> list[Path]:
    files = _own_files(root, "*.png")
    rank = {name: i for i, name in enumerate(FIGURE_ORDER)}
    return sorted(files, key=lambda p: (len(p.relative_to(root).parts), p.parent.as_posix(),
                                        rank.get(p.name, len(rank)), p.name))


def _scatter(records: Sequence[dict]) -> bytes | None:
    """Wheel energy vs travel time of every ok run, by controller and traffic."""
    ok = [r for r in records if r.get("status") == "ok"]
    if not ok:
        return None
    fig = new_figure((7, 4.5), dpi=REPORT_DPI, layout=None)
    ax = fig.subplots()
    for key in sorted({(r["controller"], r["traffic"]) for r in ok}):
        pts = [r["summary"] for r in ok if (r["controller"], r["traffic"]) == key]
        ax.scatter(
            [s["travel_time_s"] for s in pts],
            [s["wheel_energy_kwh"] for s in pts],
            s=18,
            marker="*" if key[0] == "acc-only" else "o",
            label=f"{key[0]}, traffic {key[1]}",
        )
    ax.set_xlabel("travel time [s]")
    ax.set_ylabel("positive wheel energy [kWh]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return png_bytes(fig)


def _sweep_body(root: Path, data: dict) -> list[str]:
    recs = data.get("runs", [])
    recs = [r for r in recs if isinstance(r, dict)] if isinstance(recs, list) else []
    flat = [
        {
            **{k: r.get(k) for k in ("key", "status", "controller", "traffic", "seed")},
            **{
                k: (r.get("summary") or {}).get(k)
                for k in RUN_COLUMNS
                if k not in ("key", "status", "controller", "traffic", "seed")
            },
        }
        for r in recs
    ]
    parts = [
        f"<h2>Sweep: {html.escape(str(data.get('scenario')))}</h2>",
        f"<p>{len(recs)} runs; lambdas {html.escape(format_value('lambda', data.get('lambdas')))}; seeds "
        f"{html.escape(str(data.get('seeds')))}; "
        f"traffic {html.escape(str(data.get('traffic')))}</p>",
        "<h3>Per configuration (mean over ok runs)</h3>",
        _table(data.get("table", [])),
    ]
    png = _scatter(recs)
    if png:
        parts.append(_img(png, "Positive wheel energy against travel time of every run, by controller and traffic."))
    errors = [r for r in recs if r.get("status") != "ok"]
    if errors:
        parts.append(f'<h3 class="err">Errors ({len(errors)})</h3>')
        for r in errors:
            parts.append(
                f"<p class=err>{html.escape(r['key'])}: {html.escape(r.get('error', ''))}</p>"
                f"<pre>{html.escape(r.get('traceback', ''))}</pre>"
            )
    parts += [
        f"<h3>Runs (first {MAX_RUN_ROWS})</h3>" if len(flat) > MAX_RUN_ROWS else "<h3>Runs</h3>",
        _table(flat[:MAX_RUN_ROWS], RUN_COLUMNS),
    ]
    return parts


def _compare_body(root: Path, data: dict) -> list[str]:
    parts = [
        f"<h2>Comparison: {html.escape(str(data.get('scenario')))}</h2>",
        f"<p>traffic {html.escape(str(data.get('traffic')))}; "
        f"seeds {html.escape(str(data.get('seeds')))}; "
        f"lambda {html.escape(_fmt('lambda', data.get('lambda')))}</p>",
        _table(data.get("table", [])),
    ]
    bound = data.get("bound")
    if isinstance(bound, dict) and bound.get("note"):
        parts.append(f"<p>{html.escape(str(bound['note']))}</p>")
    runs = []
    for summ in _own_files(root, "summary.json", 1):
        if summ.parent == root:
            continue
        s = _read_json(summ)
        if not isinstance(s, dict):
            continue
        runs.append({"run": summ.parent.name, **{k: s.get(k) for k in RUN_COLUMNS[2:]}})
    parts += ["<h3>Runs</h3>", _table(runs, ["run", *RUN_COLUMNS[2:]])]
    return parts


def _generic_body(root: Path) -> list[str]:
    parts = [f"<h2>{html.escape(root.name)}</h2>"]
    for p in _own_files(root, "*.json"):
        d = _read_json(p)
        if not isinstance(d, dict):
            continue
        scalars = {
            k: v for k, v in d.items() if isinstance(v, str | int | float | bool) or v is None
        }
        parts += [
            f"<h3>{html.escape(str(p.relative_to(root)))}</h3>",
            _field_table(scalars),
        ]
    return parts


def _read_columns(path: Path) -> dict[str, list[str]] | None:
    """A CSV file's columns (strings as written), ``None`` (with a warning) if it cannot be read."""
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        warnings.warn(f"report: skipped {path} ({type(exc).__name__}: {exc})", stacklevel=2)
        return None
    return {k: [r[k] for r in rows] for k in (rows[0].keys() if rows else ())}


def _trip_views(root: Path) -> list[str]:
    """The interactive trip view of the first ``MAX_TRIP_VIEWS`` run folders (``trace.csv`` with
    ``summary.json``), those with a trip figure first."""
    runs = [p.parent for p in _own_files(root, "trace.csv", 1) if (p.parent / "summary.json").is_file()]
    if not runs:
        return []
    runs.sort(key=lambda d: (not (d / "trip.png").is_file(), d != root, d.name))
    from ecoacc.plotting import interactive

    parts = ["<h2>Interactive trip view</h2>"]
    if not interactive.plotly_available():
        warnings.warn(f"report: {interactive.PLOTLY_MISSING}", stacklevel=2)
        return [*parts, f"<p class=err>Not shown: {html.escape(interactive.PLOTLY_MISSING)}.</p>"]
    parts.append("<p>Drag to zoom (double-click to reset), scroll to zoom, hover the ego's line for its "
                 "speed, wheel torque and the state of the next signal.</p>")
    embedded = False  # plotly's JavaScript goes into the page once, with the first view
    for k, run in enumerate(runs[:MAX_TRIP_VIEWS]):
        trace = _read_columns(run / "trace.csv")
        if not trace or "t_s" not in trace:
            continue
        signals = _read_columns(run / "signals.csv") if (run / "signals.csv").is_file() else None
        sig_rows = ([dict(zip(signals, vals, strict=True)) for vals in zip(*signals.values(), strict=True)]
                    if signals else [])
        traffic = _read_columns(run / "traffic.csv") if (run / "traffic.csv").is_file() else None
        summ = _read_json(run / "summary.json")
        name = "this run" if run == root else run.name
        title = name
        if isinstance(summ, dict):
            title = (f"{name}: {summ.get('controller')}, traffic {summ.get('traffic')}, seed {summ.get('seed')}, "
                     f"{format_value('travel_time_s', summ.get('travel_time_s'))} s")
        fig = interactive.trip_view_figure(trace, signals=sig_rows, traffic=traffic, title=title)
        parts.append(interactive.trip_view_html(fig, include_plotlyjs=not embedded, div_id=f"trip-view-{k}"))
        embedded = True
    return parts


def build_report(directory: Path) -> Path:
    """Write ``directory/report.html`` (self-contained) and return its path.

    Raises
    ------
    ConfigError
        If ``directory`` is not a folder.
    """
    root = Path(directory)
    if not root.is_dir():
        raise ConfigError(
            "directory",
            str(directory),
            "an existing folder (a sweep, compare, run, campaign or experiment output)",
        )
    sweep = _read_json(root / "sweep.json") if (root / "sweep.json").is_file() else None
    compare = _read_json(root / "compare.json") if (root / "compare.json").is_file() else None
    if isinstance(sweep, dict):
        parts = _sweep_body(root, sweep)
    elif isinstance(compare, dict):
        parts = _compare_body(root, compare)
    else:
        parts = _generic_body(root)
    parts += _trip_views(root)
    figs = _pngs(root)
    if figs:
        parts.append("<h2>Figures</h2>")
        parts += [_img(p.read_bytes(), figure_caption(p.relative_to(root))) for p in figs]
    doc = (
        "<!DOCTYPE html><html><head><meta charset='utf-8'>"
        f"<title>ecoacc report: {html.escape(root.name)}</title><style>{STYLE}</style></head>"
        f"<body><h1>ecoacc report: {html.escape(root.name)}</h1>"
        + "\n".join(parts)
        + f"<hr><p>ecoacc {html.escape(__version__)}</p></body></html>\n"
    )
    out = root / REPORT_NAME
    atomic_write_text(out, doc)
    return out
