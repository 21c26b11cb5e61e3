"""The HTML report is one self-contained file: embedded PNGs, tables, no external reference."""

from __future__ import annotations

import base64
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
    assert not re.search(r"<script|<link|src=\"(?!data:)", html_text), "no external resource"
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
    assert_self_contained(text, min_images=4)  # speed_time and torque of each run
    assert "acc-only_seed0" in text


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
