"""seacd animate: the HTML page holds the recorded frames, and they are the run's."""

from __future__ import annotations

import base64
import math
import re

import pytest

from seacd_drake.cli.main import main
from seacd_drake.metrics.trace import DenseTrace
from seacd_drake.report import animation
from seacd_drake.scenarios import make_scenario
from seacd_drake.simulation.experiment import simulate

msgpack = pytest.importorskip("msgpack")


def messages(html: str) -> list[dict]:
    """The Meshcat commands StaticHtml embeds (base64 msgpack)."""
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [msgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_animate_writes_a_page_with_the_runs_frames(tmp_path, capsys):
    out = tmp_path / "anim.html"
    overrides = ["duration=1.6"]
    args = ["animate", "--scenario", "impact", "--strategy", "passive", "--out", str(out),
            "--fps", "25", "--t-start", "0.9", "--t-end", "1.5"]
    for o in overrides:
        args += ["--set", o]
    assert main(args) == 0
    html = out.read_text()
    assert html.lstrip().lower().startswith("<!doctype html") or "<html" in html[:2000]
    msgs = messages(html)
    objects = {m["path"] for m in msgs if m["type"] == "set_object"}
    assert {"/drake/sea/arm/bar", "/drake/sea/motor/hub", "/drake/sea/obstacle",
            "/drake/sea/spring/coil0"} <= objects
    (anim,) = [m for m in msgs if m["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in anim["animations"]}
    assert clips["/drake/sea/arm"]["fps"] == 25.0
    (quat,) = [t for t in clips["/drake/sea/arm"]["tracks"] if t["name"] == ".quaternion"]
    frames = [k["time"] for k in quat["keys"]]
    assert frames[-1] == round(0.6 * 25)  # 16 frames over [0.9, 1.5] s: 0..15
    # every recorded arm pose is the simulated arm angle at that frame's time
    run = simulate(make_scenario("impact", overrides=overrides), "passive")
    dense = DenseTrace(run.trace)
    for key in quat["keys"]:
        thl = float(dense.value("thl", [0.9 + key["time"] / 25])[0])
        x, y, z, w = key["value"]
        assert abs(x) < 1e-12 and abs(y) < 1e-12
        assert math.atan2(z, w) * 2 == pytest.approx(
            math.remainder(thl, 2 * math.pi), abs=1e-9)
    (marker,) = [t for t in clips["/drake/sea/contact"]["tracks"] if t["name"] == ".position"]
    shown = [k["time"] for k in marker["keys"] if k["value"][2] > 0]
    touching = [i for i in range(16)
                if dense.value("in_contact", [0.9 + i / 25])[0] > 0.5]
    assert shown and set(shown) <= set(touching), "the contact marker shows contact"


def test_meshcat_listens_on_loopback_only(tmp_path, monkeypatch):
    hosts = []
    real = animation.Meshcat

    def spy(params):
        hosts.append(params.host)
        return real(params)

    monkeypatch.setattr(animation, "Meshcat", spy)
    run = simulate(make_scenario("ideal", overrides=["duration=1.2"]), "passive")
    path, frames = animation.record_html(run, tmp_path / "a.html", fps=10)
    assert hosts == ["localhost"] and frames == 6  # 0.7, 0.8, ..., 1.2 s
    assert path.stat().st_size > 100_000  # three.js inside: self-contained


def test_bad_output_name_is_bad_input(capsys):
    assert main(["animate", "--scenario", "ideal", "--strategy", "passive",
                 "--out", "x.png"]) == 2
    assert ".html" in capsys.readouterr().err
