"""A Meshcat animation of a run: motor hub, spring, arm (and the obstacle).

The run is simulated first (:func:`seacd_drake.simulation.experiment.simulate`); its
trace is resampled at ``fps`` and replayed into a Meshcat *recording*, which
``StaticHtml`` exports as one self-contained page (three.js and the frames
inside; no server needed to view it). Meshcat listens on loopback only
(``MeshcatParams(host="localhost")``) while it records, and is closed after.

Scene (top view, the joint axis is z): the motor hub is a disc with a marker
at ``thm``; the spring is a row of coils along the arc from the hub's marker
to the arm, so it visibly stretches with the arm-motor error; the arm is a
bar at ``thl``; in the impact scenario the obstacle is a block at its angle,
with a red
marker on its face while the arm touches it.

The page gets a small overlay (:func:`overlay_html`, injected before
``</body>``): a caption (scenario, strategy, key metrics with their labels
from report.labels), a readout of the simulated time, and Play/Pause and
Replay buttons driving Meshcat's animator (the stock control sits under
"Open Controls -> Animations"). The camera looks down on the box the arm
sweeps in the animated window (:func:`camera_pose`), so the arm fills the
view.
"""

from __future__ import annotations

import html as html_text
import json
import logging
import math
from collections.abc import Mapping
from pathlib import Path
from typing import NamedTuple

import numpy as np
from pydrake.geometry import Box, Cylinder, Meshcat, MeshcatParams, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix

from seacd_drake.metrics.dense import DenseTrace
from seacd_drake.report.labels import label

ARM_LENGTH, HUB_RADIUS, SPRING_RADIUS, COILS = 0.5, 0.08, 0.12, 14


def _rotation(angle: float) -> RotationMatrix:
    return RotationMatrix.MakeZRotation(angle)


def _polar(angle: float, radius: float, z: float = 0.0) -> list[float]:
    return [radius * math.cos(angle), radius * math.sin(angle), z]


def window(
    move_start: float, run_end: float, t_start: float | None = None, t_end: float | None = None
) -> tuple[float, float]:
    """The animated window ``[t0, t1]``: by default from 0.3 s before the move
    to 4 s after it; an end past the run (given or default) clipped to it."""
    t0 = max(0.0, move_start - 0.3) if t_start is None else t_start
    t1 = min(run_end, move_start + 4.0 if t_end is None else t_end)
    return t0, t1


def frame_count(t_start: float, t_end: float, fps: float) -> int:
    """Frames of the window ``[t_start, t_end]`` at ``fps``: both ends included."""
    return int(math.floor((t_end - t_start) * fps + 1e-9)) + 1


def _frames(run, fps: float, t_start: float, t_end: float) -> dict[str, np.ndarray]:
    """Signals at ``t_start + i/fps`` up to ``t_end`` (Hermite between steps)."""
    dense = DenseTrace(run.trace)
    n = frame_count(t_start, t_end, fps)
    t = np.minimum(t_start + np.arange(n) / fps, dense.t_end)
    frames = {"t": t, "thm": dense.value("thm", t), "thl": dense.value("thl", t)}
    if "in_contact" in run.trace.columns:
        frames["in_contact"] = dense.value("in_contact", t)
    return frames


def _scene(meshcat: Meshcat, obstacle_angle: float | None) -> None:
    meshcat.SetObject("sea/motor/hub", Cylinder(HUB_RADIUS, 0.04), Rgba(0.25, 0.4, 0.8, 1))
    meshcat.SetObject("sea/motor/marker", Box(0.03, 0.03, 0.05), Rgba(1, 1, 1, 1))
    meshcat.SetTransform("sea/motor/marker", RigidTransform(_polar(0.0, HUB_RADIUS * 0.75, 0.01)))
    for i in range(COILS):
        meshcat.SetObject(f"sea/spring/coil{i}", Sphere(0.012), Rgba(0.2, 0.7, 0.3, 1))
    meshcat.SetObject("sea/arm/bar", Box(ARM_LENGTH, 0.03, 0.03), Rgba(0.9, 0.35, 0.2, 1))
    meshcat.SetTransform("sea/arm/bar", RigidTransform([ARM_LENGTH / 2, 0.0, 0.05]))
    meshcat.SetObject("sea/arm/tip", Sphere(0.035), Rgba(0.9, 0.35, 0.2, 1))
    meshcat.SetTransform("sea/arm/tip", RigidTransform([ARM_LENGTH, 0.0, 0.05]))
    if obstacle_angle is not None:
        # a block just beyond the arm's tip side, its face at the obstacle angle
        meshcat.SetObject("sea/obstacle", Box(0.04, 0.25, 0.12), Rgba(0.5, 0.5, 0.5, 1))
        centre = obstacle_angle + math.atan2(0.02, ARM_LENGTH)
        meshcat.SetTransform(
            "sea/obstacle",
            RigidTransform(
                _rotation(obstacle_angle + math.pi / 2), _polar(centre, ARM_LENGTH * 0.85, 0.05)
            ),
        )
        meshcat.SetObject("sea/contact", Sphere(0.04), Rgba(0.95, 0.1, 0.1, 1))
        meshcat.SetTransform("sea/contact", RigidTransform([0.0, 0.0, -50.0]))
    meshcat.SetProperty("/Background", "visible", False)
    meshcat.SetProperty("/Grid", "visible", False)
    meshcat.SetProperty("/Axes", "visible", False)


#: Meshcat's vertical field of view (three.js PerspectiveCamera), degrees
CAMERA_FOV_DEG = 75.0


def camera_pose(
    thl: np.ndarray, obstacle_angle: float | None = None, aspect: float = 1.5, margin: float = 1.5
) -> tuple[np.ndarray, np.ndarray]:
    """Camera position and target (m) that frame the hub and every arm pose
    of ``thl`` (rad; and the obstacle): the box they span, seen from above
    and a little in front, at the distance where it just fits the view."""
    angles = np.concatenate(
        [np.asarray(thl, dtype=float), [] if obstacle_angle is None else [obstacle_angle]]
    )
    reach = ARM_LENGTH + 0.04
    xs = np.concatenate([reach * np.cos(angles), [-HUB_RADIUS, HUB_RADIUS]])
    ys = np.concatenate([reach * np.sin(angles), [-HUB_RADIUS, HUB_RADIUS]])
    centre = np.array([0.5 * (xs.min() + xs.max()), 0.5 * (ys.min() + ys.max()), 0.0])
    half_height = 0.5 * (ys.max() - ys.min())
    half_width = 0.5 * (xs.max() - xs.min())
    half = margin * max(half_height, half_width / aspect)
    distance = half / math.tan(math.radians(CAMERA_FOV_DEG) / 2)
    tilt = math.radians(15.0)  # from the vertical, towards -y: depth cues
    position = centre + distance * np.array([0.0, -math.sin(tilt), math.cos(tilt)])
    return position, centre


#: metrics in the caption, when the run has them
CAPTION_METRICS = (
    "crossing_time_s",
    "max_overshoot_deg",
    "largest_error_deg",
    "ringing_time_s",
    "ise_deg2s",
    "damping_effort_s",
    "peak_contact_torque_nm",
    "peak_spring_torque_nm",
)


def caption_text(scenario_kind: str, strategy: str, metrics: Mapping) -> tuple[str, str]:
    """The caption's title and its line of key metrics (labels as in every
    table; metrics that do not exist for the run are left out)."""
    parts = []
    for key in CAPTION_METRICS:
        value = metrics.get(key)
        if isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value):
            parts.append(f"{label(key)} {value:.3g}")
    return f"{scenario_kind} / {strategy}", " · ".join(parts)


def overlay_html(title: str, line: str, t_start: float, move_start: float) -> str:
    """The caption, time readout and play/replay buttons, as HTML and a
    script that drives the page's Meshcat animator (``viewer.animator``)."""
    config = json.dumps({"t0": t_start, "move": move_start})
    box = (
        "position:fixed;left:0;right:0;z-index:20;padding:8px 14px;"
        "font:15px/1.35 sans-serif;background:rgba(255,255,255,0.9);color:#111"
    )
    button = "font:15px sans-serif;padding:4px 14px;margin-right:8px;cursor:pointer"
    return f"""
<div id="seacd-caption" style="{box};top:0">
  <b id="seacd-title">{html_text.escape(title)}</b>
  <div id="seacd-metrics">{html_text.escape(line)}</div>
</div>
<div id="seacd-controls" style="{box};bottom:0">
  <button id="seacd-play" type="button" style="{button}">Pause</button>
  <button id="seacd-replay" type="button" style="{button}">Replay</button>
  <span id="seacd-time" style="font-variant-numeric:tabular-nums">t = {t_start:.2f} s</span>
</div>
<script>
(function () {{
  const cfg = {config};
  const play = document.getElementById("seacd-play");
  const replay = document.getElementById("seacd-replay");
  const readout = document.getElementById("seacd-time");
  function animator() {{
    return (typeof viewer !== "undefined" && viewer.animator) ? viewer.animator : null;
  }}
  play.onclick = function () {{
    const a = animator();
    if (!a) return;
    if (a.playing) {{ a.pause(); return; }}
    if (a.duration > 0 && a.time >= a.duration - 1e-6) a.reset();
    a.play();
  }};
  replay.onclick = function () {{
    const a = animator();
    if (!a) return;
    a.reset();
    a.play();
  }};
  function tick() {{
    const a = animator();
    if (a) {{
      const t = cfg.t0 + a.time;
      const since = t - cfg.move;
      readout.textContent = "t = " + t.toFixed(2) + " s (" + (since >= 0 ? "+" : "")
        + since.toFixed(2) + " s from the move start)";
      play.textContent = a.playing ? "Pause" : "Play";
    }}
    window.requestAnimationFrame(tick);
  }}
  window.requestAnimationFrame(tick);
}})();
</script>
"""


class AnimationFile(NamedTuple):
    """A written animation page and how many frames it holds."""

    path: Path
    frames: int


def _quiet_meshcat(params: MeshcatParams) -> Meshcat:
    """A Meshcat server without Drake's "listening for connections" line: it
    only records here, nobody is meant to connect."""
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(max(level, logging.WARNING))
    try:
        return Meshcat(params)
    finally:
        drake_log.setLevel(level)


def record_html(
    run,
    path: str | Path,
    *,
    fps: float = 60.0,
    t_start: float | None = None,
    t_end: float | None = None,
    port: int | None = None,
) -> AnimationFile:
    """Write the run's animation as a self-contained HTML page; returns the
    path and the number of frames. A ``t_end`` past the run is clipped to it."""
    scenario = run.scenario
    move_start = scenario.move.move_start
    t0, t1 = window(move_start, float(run.trace.time[-1]), t_start, t_end)
    if not t1 > t0:
        raise ValueError(f"animation window [{t0:g}, {t1:g}] s is empty")
    frames = _frames(run, fps, t0, t1)
    obstacle = scenario.obstacle_angle()
    params = MeshcatParams(host="localhost")
    if port is not None:
        params.port = port
    meshcat = _quiet_meshcat(params)
    try:
        _scene(meshcat, obstacle)
        position, target = camera_pose(frames["thl"], obstacle)
        meshcat.SetCameraPose(position, target)
        meshcat.StartRecording(frames_per_second=fps, set_visualizations_while_recording=False)
        for i in range(frames["t"].size):
            # Meshcat files a pose under frame floor(time * fps): a time of
            # exactly i / fps can round down onto frame i - 1 (and overwrite
            # it), so aim a quarter frame in
            ta = (i + 0.25) / fps
            thm, thl = float(frames["thm"][i]), float(frames["thl"][i])
            meshcat.SetTransform("sea/motor", RigidTransform(_rotation(thm)), ta)
            meshcat.SetTransform("sea/arm", RigidTransform(_rotation(thl)), ta)
            for c in range(COILS):
                s = (c + 0.5) / COILS
                angle = thm + s * (thl - thm)
                meshcat.SetTransform(
                    f"sea/spring/coil{c}",
                    RigidTransform(
                        _polar(angle, SPRING_RADIUS + 0.015 * math.sin(2 * math.pi * c / 2), 0.03)
                    ),
                    ta,
                )
            if obstacle is not None:
                # a red flash on the obstacle's face while the arm touches it
                # (moved out of sight otherwise: transforms animate reliably)
                touching = frames["in_contact"][i] > 0.5
                meshcat.SetTransform(
                    "sea/contact",
                    RigidTransform(
                        _polar(obstacle, ARM_LENGTH * 0.9, 0.13) if touching else [0.0, 0.0, -50.0]
                    ),
                    ta,
                )
        meshcat.StopRecording()
        meshcat.PublishRecording()
        html = meshcat.StaticHtml()
    finally:
        del meshcat  # closes the server
    title, line = caption_text(scenario.kind, run.strategy, run.metrics)
    overlay = overlay_html(title, line, float(frames["t"][0]), move_start)
    cut = html.rfind("</body>")
    html = html[:cut] + overlay + html[cut:] if cut >= 0 else html + overlay
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(html)
    return AnimationFile(path, int(frames["t"].size))


#: headless Chromium on this kind of machine: no sandbox as root, no GPU, and
#: no background networking (the network is closed)
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


def _chromium(
    html: str | Path, extra: list[str], at_seconds: float, size: tuple[int, int], timeout: float
) -> str | None:
    """Run headless Chromium on ``html`` with ``extra`` flags; its stdout,
    or None when no ``chromium`` is installed."""
    import shutil
    import subprocess
    import tempfile

    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        return None
    with tempfile.TemporaryDirectory() as profile:
        done = subprocess.run(
            [
                browser,
                *CHROMIUM_FLAGS,
                f"--user-data-dir={profile}",
                f"--window-size={size[0]},{size[1]}",
                f"--virtual-time-budget={int(at_seconds * 1000)}",
                *extra,
                Path(html).resolve().as_uri(),
            ],
            check=True,
            capture_output=True,
            text=True,
            timeout=timeout,
        )
    return done.stdout


def screenshot(
    html: str | Path,
    png: str | Path,
    at_seconds: float = 1.4,
    size: tuple[int, int] = (640, 480),
    timeout: float = 180.0,
) -> Path | None:
    """A PNG of the page ``at_seconds`` into its animation, by headless
    Chromium; None when no ``chromium`` is installed."""
    png = Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    if _chromium(html, [f"--screenshot={png.resolve()}"], at_seconds, size, timeout) is None:
        return None
    return png


def rendered_dom(html: str | Path, at_seconds: float = 1.4, timeout: float = 180.0) -> str | None:
    """The page's DOM ``at_seconds`` in (after its scripts ran), by headless
    Chromium's ``--dump-dom``; None when no ``chromium`` is installed."""
    return _chromium(html, ["--dump-dom"], at_seconds, (1200, 800), timeout)
