"""The demo pipeline on a small run: every output file, the report's images, metrics that agree with the files."""

from __future__ import annotations

import base64
import json
import re
from dataclasses import replace

import numpy as np
import pytest

from synergrasp.io import read_grasps, read_model
from synergrasp.pipeline import run_demo
from synergrasp.pipeline.ledger import Ledger, code_version, step_key
from synergrasp.pipeline.paper2 import Paper2Settings
from synergrasp.progress import Console

SMALL = Paper2Settings(object="sphere:diameter=0.08", positions=1, orientations=40, trials=8, validate_generated=4,
                       component_range=(1, 3), workers=1)


def test_step_keys_change_with_settings_inputs_and_code(monkeypatch):
    key = step_key("learn", SMALL, "abc")
    assert key == step_key("learn", Paper2Settings(**{f: getattr(SMALL, f) for f in SMALL.__dataclass_fields__}),
                           "abc")
    assert len({key, step_key("learn", SMALL, "abd"), step_key("synthesize", SMALL, "abc"),
                step_key("learn", replace(SMALL, radius=0.3), "abc")}) == 4
    monkeypatch.setattr("synergrasp.pipeline.ledger.code_version", lambda: "another")
    assert step_key("learn", SMALL, "abc") != key
    assert len(code_version()) == 16


def test_ledger_round_trip_parts_and_a_broken_file(tmp_path):
    (tmp_path / "synth.h5").write_bytes(b"x")
    ledger = Ledger(tmp_path)
    assert not ledger.fresh(tmp_path / "synth.h5", "k1")
    ledger.record(tmp_path / "synth.h5", "k1")
    ledger.record(tmp_path / "synth.h5", "k2", part="physics")
    again = Ledger(tmp_path)
    assert again.fresh(tmp_path / "synth.h5", "k1") and not again.fresh(tmp_path / "synth.h5", "k2")
    assert again.fresh(tmp_path / "synth.h5", "k2", part="physics")
    (tmp_path / "synth.h5").unlink()
    assert not again.fresh(tmp_path / "synth.h5", "k1")  # recorded, but the file is gone
    (tmp_path / "steps.json").write_text("{not json")
    assert Ledger(tmp_path).entries == {}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    lines: list[str] = []
    metrics = run_demo(out, paper=2, paper2=SMALL, console=Console(write=lines.append))
    return out, metrics, lines


@pytest.mark.slow
def test_every_output_is_written_and_agrees_with_the_metrics(run):
    out, metrics, _ = run
    for name in ("grasps.h5", "model.h5", "gmr_model.h5", "synth.h5", "gmr_synth.h5", "metrics.json", "report.html"):
        assert (out / name).is_file(), name
    grasps = read_grasps(out / "grasps.h5")
    assert len(grasps) == 40 and bool(grasps.attrs["complete"])
    p2 = json.loads((out / "metrics.json").read_text())["paper2"]
    assert p2["generation"]["feasible"] == int(grasps.feasible.sum()) == metrics["paper2"]["generation"]["feasible"]
    synth = read_grasps(out / "synth.h5")
    assert synth.success is not None and len(synth) == 8
    assert p2["physics_success_rate"]["synthesized"] == pytest.approx(float(np.mean(synth.success)))
    model = read_model(out / "model.h5")
    assert p2["learning"]["n_components"] == model.gmm.n_components


@pytest.mark.slow
def test_the_run_reports_progress_and_each_steps_time(run):
    _, metrics, lines = run
    steps = ["generate", "learn", "learn GMR", "synthesize + refine", "GMR synthesize + refine", "physics", "figures"]
    assert list(metrics["step_seconds"]) == [f"paper 2: {step}" for step in steps]
    assert sum(metrics["step_seconds"].values()) > 0
    # not a terminal: a line at each tenth of a counted job, ending at 100 %
    trials = [int(line.split()[1]) for line in lines if line.startswith("  trials: ")]
    assert trials == sorted(set(trials)) and trials[-1] == 100
    assert any(line.startswith("  trials: 100 % (40/40, ") for line in lines)
    assert any(line.startswith("  preshapes refined: 100 %") for line in lines)
    table = lines[lines.index("step times:") + 1:-1]
    assert [line.split("  ")[1].strip() for line in table] == [*metrics["step_seconds"], "total"]


@pytest.mark.slow
def test_report_embeds_every_figure_as_a_png(run):
    out, _, _ = run
    html = (out / "report.html").read_text()
    images = re.findall(r'src="data:image/png;base64,([^"]+)"', html)
    assert len(images) >= 8
    assert all(base64.b64decode(data)[:8] == b"\x89PNG\r\n\x1a\n" for data in images)
    assert "2674/3185" in html  # the paper's numbers stand beside ours


@pytest.mark.slow
def test_a_second_run_keeps_the_finished_steps(run):
    out, _, _ = run
    before = {p.name: p.stat().st_mtime_ns for p in out.glob("*.h5")}
    lines: list[str] = []
    run_demo(out, paper=2, paper2=SMALL, console=Console(write=lines.append))
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("*.h5")} == before
    assert any("kept" in line for line in lines)


@pytest.mark.slow
def test_the_demo_report_has_no_missing_image_in_a_browser(run):
    from browser import chromium_path, inspect_page

    if chromium_path() is None:
        pytest.skip("chromium is not installed (apt-get install chromium)")
    out, _, _ = run
    broken = "Array.from(document.images).filter(i => !i.complete || i.naturalWidth === 0).length"
    assert inspect_page(out / "report.html", broken, screenshot=out / "report.png") == 0
    assert inspect_page(out / "report.html", "document.images.length") >= 8
