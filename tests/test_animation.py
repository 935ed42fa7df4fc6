"""seacd animate: the HTML page holds the recorded frames, and they are the run's."""

from __future__ import annotations

import base64
import math
import re
from pathlib import Path

import numpy as np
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
    args = [
        "animate",
        "--scenario",
        "impact",
        "--strategy",
        "passive",
        "--out",
        str(out),
        "--fps",
        "25",
        "--t-start",
        "0.9",
        "--t-end",
        "1.5",
    ]
    for o in overrides:
        args += ["--set", o]
    assert main(args) == 0
    html = out.read_text()
    assert html.lstrip().lower().startswith("<!doctype html") or "<html" in html[:2000]
    msgs = messages(html)
    objects = {m["path"] for m in msgs if m["type"] == "set_object"}
    assert {
        "/drake/sea/arm/bar",
        "/drake/sea/motor/hub",
        "/drake/sea/obstacle",
        "/drake/sea/spring/coil0",
    } <= objects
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
        assert math.atan2(z, w) * 2 == pytest.approx(math.remainder(thl, 2 * math.pi), abs=1e-9)
    (marker,) = [t for t in clips["/drake/sea/contact"]["tracks"] if t["name"] == ".position"]
    shown = [k["time"] for k in marker["keys"] if k["value"][2] > 0]
    touching = [i for i in range(16) if dense.value("in_contact", [0.9 + i / 25])[0] > 0.5]
    assert shown and set(shown) <= set(touching), "the contact marker shows contact"


def test_a_window_past_the_run_is_clipped_to_it(tmp_path, capsys):
    # --t-end past the run's 1.2 s: a note, and the frames of [1.0, 1.2] s
    argv = ["animate", "--scenario", "ideal", "--strategy", "passive", "--set", "duration=1.2"]
    argv += ["--fps", "10", "--t-start", "1.0", "--out"]
    assert main([*argv, str(tmp_path / "past.html"), "--t-end", "50"]) == 0
    err = capsys.readouterr().err
    assert "--t-end = 50 s is past the run's end: the window is clipped to 1.2 s" in err
    assert "(3 frames," in err  # 1.0, 1.1, 1.2 s
    assert main([*argv, str(tmp_path / "end.html"), "--t-end", "1.2"]) == 0
    err = capsys.readouterr().err
    assert "clipped" not in err and "(3 frames," in err
    run = simulate(make_scenario("ideal", overrides=["duration=1.2"]), "passive")
    _, frames = animation.record_html(run, tmp_path / "api.html", fps=10, t_start=1.0, t_end=9.0)
    assert frames == 3  # the Python API clips too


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
    assert main(["animate", "--scenario", "ideal", "--strategy", "passive", "--out", "x.png"]) == 2
    assert ".html" in capsys.readouterr().err


CHROMIUM = Path("/usr/bin/chromium")


def test_caption_names_the_run_with_its_labels():
    title, line = animation.caption_text(
        "ideal",
        "bang-bang",
        {
            "max_overshoot_deg": 34.02,
            "ise_deg2s": None,
            "damping_effort_s": float("nan"),
            "crossing_time_s": 0.391,
        },
    )
    assert title == "ideal / bang-bang"
    assert line == "crossing (s) 0.391 · overshoot (deg) 34"  # missing and NaN left out


def test_camera_frames_the_swept_arm():
    # The arm sweeps 0..90 deg: the box is x in [-hub, reach], y in [-hub, reach];
    # the camera looks at its centre from a distance that just fits it.
    position, target = animation.camera_pose(np.radians([0.0, 45.0, 90.0]), aspect=1.0, margin=1.0)
    reach = animation.ARM_LENGTH + 0.04
    centre = 0.5 * (reach - animation.HUB_RADIUS)
    assert target == pytest.approx([centre, centre, 0.0])
    half = 0.5 * (reach + animation.HUB_RADIUS)
    distance = half / math.tan(math.radians(animation.CAMERA_FOV_DEG / 2))
    assert np.linalg.norm(position - target) == pytest.approx(distance)
    assert position[2] > 0.9 * distance  # from above


@pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason="needs /usr/bin/chromium (Debian package chromium) for a headless screenshot",
)
def test_page_draws_the_scene_with_caption_time_and_controls(tmp_path):
    from PIL import Image

    run = simulate(make_scenario("impact", overrides=["duration=1.6"]), "passive")
    path, _ = animation.record_html(run, tmp_path / "a.html", fps=25)
    html = path.read_text()
    assert 'id="seacd-play"' in html and 'id="seacd-replay"' in html
    png = animation.screenshot(path, tmp_path / "a.png", at_seconds=5.0, size=(1200, 800))
    image = np.asarray(Image.open(png).convert("RGB"), dtype=float)
    assert image.shape == (800, 1200, 3)
    canvas = image[80:740].mean(axis=2)  # between the caption and the controls
    # a blank canvas is one colour; the drawn scene is not, and the arm
    # (orange bar) is there, large
    assert canvas.std() > 15.0
    rgb = image[80:740]
    arm = (rgb[..., 0] > 200) & (rgb[..., 1] > 80) & (rgb[..., 1] < 150) & (rgb[..., 2] < 110)
    assert arm.sum() > 5000
    assert (canvas < 235).mean() > 0.04  # the scene covers a good part of the view
    # the caption is drawn: dark text pixels in its strip
    assert (image[:55, :900].mean(axis=2) < 100).sum() > 500
    # and the script ran: the DOM after the page's time holds the readout
    dom = animation.rendered_dom(path, at_seconds=5.0)
    assert "impact / passive" in dom
    assert "from the move start" in dom
