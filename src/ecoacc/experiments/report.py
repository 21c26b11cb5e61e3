"""One self-contained HTML report of a sweep, a comparison or a paper-experiment folder.

:func:`build_report` writes ``DIR/report.html``: tables and every figure embedded as a base64
PNG, no external file, script or style sheet, so it opens from disk without a server.

- a **sweep** folder (``sweep.json``, :mod:`ecoacc.experiments.sweep`): the per-configuration
  table, a wheel-energy vs travel-time scatter (drawn here), the runs and the errors;
- a **compare** folder (``compare.json`` and per-run folders with ``summary.json``,
  :func:`ecoacc.experiments.runs.compare`): the controller table, the runs and their figures;
- any other folder: every ``*.json`` object's scalar fields and every ``*.png`` (two levels deep),
  e.g. the output of :func:`ecoacc.experiments.paper.run_experiment`.
"""

from __future__ import annotations

import base64
import html
import json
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
    "fuel_equiv_g",
    "stops",
    "red_light_violations",
    "collisions",
)
STYLE = """body{font-family:sans-serif;margin:2em;max-width:1200px}
table{border-collapse:collapse;margin:1em 0;
font-size:13px}td,th{border:1px solid #ccc;padding:3px 6px;text-align:right}th{background:#eee}
td:first-child,th:first-child{text-align:left}
img{max-width:100%;border:1px solid #ddd;margin:.5em 0}
.err{color:#b00}pre{background:#f6f6f6;padding:.5em;overflow:auto;font-size:12px}"""


def _fmt(x) -> str:
    if x is None:
        return ""
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x)


def _table(rows: Sequence[dict], columns: Sequence[str] | None = None) -> str:
    if not rows:
        return "<p>(none)</p>"
    cols = list(columns) if columns else list(dict.fromkeys(k for r in rows for k in r))
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(_fmt(r.get(c)))}</td>" for c in cols) + "</tr>"
        for r in rows
    )
    return f"<table><tr>{head}</tr>{body}</table>"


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


def _pngs(root: Path) -> list[Path]:
    return _own_files(root, "*.png")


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
    ax.set_ylabel("wheel energy [kWh]")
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
        f"<p>{len(recs)} runs; lambdas {html.escape(str(data.get('lambdas')))}; seeds "
        f"{html.escape(str(data.get('seeds')))}; "
        f"traffic {html.escape(str(data.get('traffic')))}</p>",
        "<h3>Per configuration (mean over ok runs)</h3>",
        _table(data.get("table", [])),
    ]
    png = _scatter(recs)
    if png:
        parts.append(_img(png, "wheel energy vs travel time, every run"))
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
        f"lambda {html.escape(_fmt(data.get('lambda')))}</p>",
        _table(data.get("table", [])),
    ]
    txt = root / "compare.txt"
    if txt.exists():
        parts.append(f"<pre>{html.escape(txt.read_text('utf-8'))}</pre>")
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
            _table([{"field": k, "value": v} for k, v in scalars.items()], ["field", "value"]),
        ]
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
            "an existing folder (a sweep, compare or experiment output)",
        )
    sweep = _read_json(root / "sweep.json") if (root / "sweep.json").is_file() else None
    compare = _read_json(root / "compare.json") if (root / "compare.json").is_file() else None
    if isinstance(sweep, dict):
        parts = _sweep_body(root, sweep)
    elif isinstance(compare, dict):
        parts = _compare_body(root, compare)
    else:
        parts = _generic_body(root)
    figs = _pngs(root)
    if figs:
        parts.append("<h2>Figures</h2>")
        parts += [_img(p.read_bytes(), str(p.relative_to(root))) for p in figs]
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
