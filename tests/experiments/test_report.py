"""The HTML report is one self-contained file: embedded PNGs, tables, no external reference."""

from __future__ import annotations

import base64
import csv
import json
import re

import pytest
from small_scenario import small_scenario

from ecoacc.errors import ConfigError
from ecoacc.experiments.report import build_report
from ecoacc.experiments.runs import compare
from ecoacc.experiments.sweep import run_sweep

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def assert_self_contained(html_text: str, min_images: int) -> None:
    assert html_text.startswith("<!DOCTYPE html>")
    assert not re.search(r"<script[^>]*\bsrc=", html_text), "no external script"
    page = re.sub(r"<script[^>]*>.*?</script>", "", html_text, flags=re.S)  # inline scripts (the trip view)
    assert not re.search(r"<script|<link|src=\"(?!data:)", page), "no external resource"
    images = re.findall(r'src="data:image/png;base64,([^"]+)"', html_text)
    assert len(images) >= min_images
    for b64 in images:
        assert base64.b64decode(b64)[:8] == PNG_SIGNATURE


def test_report_of_a_sweep(tmp_path):
    run_sweep(
        small_scenario(),
        lambdas=(None,),
        seeds=(0, 1),
        traffic="none",
        controllers=("eco-acc", "acc-only"),
        out_dir=tmp_path,
        workers=2,
        progress=False,
    )
    text = build_report(tmp_path).read_text()
    assert_self_contained(text, min_images=1)  # the energy/time scatter
    assert "eco-acc_none_lam-_seed1" in text and "<table>" in text


def test_report_of_a_compare_folder(tmp_path):
    compare(
        small_scenario(),
        traffic="none",
        seeds=[0],
        out_dir=tmp_path,
        controllers=("eco-acc", "acc-only"),
    )
    text = build_report(tmp_path).read_text()
    assert_self_contained(text, min_images=5)  # compare.png, trip and torque of each run
    assert "acc-only_seed0" in text
    assert (tmp_path / "compare.png").read_bytes()[:8] == PNG_SIGNATURE
    captions = re.findall(r"<figcaption>(.*?)</figcaption>", text)
    assert captions and all(c.endswith(".") and ".png" not in c for c in captions)
    assert captions[0].startswith("The controllers compared")
    cells = re.findall(r"<td>([^<]*)</td>", text)
    assert not [c for c in cells if re.fullmatch(r"[+-]?\d+\.\d{4,}", c)], "numbers at their precision"
    assert "<th>wheel energy at equal final speed [kWh]</th>" in text and "<th>travel time [s]</th>" in text
    # the interactive trip view holds the trace's speeds and torques as written in trace.csv
    pytest.importorskip("plotly")
    with open(tmp_path / "eco-acc_seed0" / "trace.csv") as fh:
        rows = list(csv.DictReader(fh))
    for col in ("v_mps", "wheel_torque_nm", "t_s"):
        assert ",".join(json.dumps(float(r[col])) for r in rows) in text, col
    assert 'id="trip-view-0"' in text and text.count("<script") >= 1


def test_report_needs_a_folder(tmp_path):
    with pytest.raises(ConfigError, match="directory"):
        build_report(tmp_path / "missing")


def test_report_embeds_only_regular_files_inside_the_folder(tmp_path):
    """A *.png symlink to a file outside the folder (or through a symlinked folder) is not
    embedded; a damaged JSON file is skipped with a warning, not a traceback."""
    import base64
    import warnings

    from ecoacc.plotting.base import new_figure, png_bytes

    fig = new_figure((2, 2))
    fig.subplots().plot([0, 1], [0, 1])
    secret = tmp_path / "outside" / "secret.png"
    secret.parent.mkdir()
    secret.write_bytes(png_bytes(fig))
    root = tmp_path / "report"
    (root / "sub").mkdir(parents=True)
    (root / "own.png").write_bytes(png_bytes(fig))
    (root / "link.png").symlink_to(secret)
    (root / "linked_dir").symlink_to(secret.parent)
    (root / "sub" / "broken.json").write_text('{"truncated": ')
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        text = build_report(root).read_text()
    assert text.count("data:image/png;base64,") == 1
    assert base64.b64encode(secret.read_bytes()).decode()[:200] not in text.replace(
        base64.b64encode((root / "own.png").read_bytes()).decode(), "")
    assert "link.png" not in text and "secret.png" not in text
    assert any("broken.json" in str(w.message) for w in caught)


def test_report_without_plotly_says_how_to_get_the_trip_view(tmp_path, monkeypatch):
    """A run folder without plotly installed: the report is written and names the extra."""
    import sys
    import warnings

    (tmp_path / "summary.json").write_text('{"controller": "acc-only", "travel_time_s": 12.34}')
    (tmp_path / "trace.csv").write_text("t_s,s_m,v_mps,wheel_torque_nm\n0,0,0,100\n0.2,0.1,1,100\n")
    monkeypatch.setitem(sys.modules, "plotly", None)  # `import plotly` raises ImportError
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        text = build_report(tmp_path).read_text()
    assert "pip install &#x27;ecoacc[report]&#x27;" in text and "<script" not in text
    assert "<td>travel time [s]</td><td>12.3</td>" in text
