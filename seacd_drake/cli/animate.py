"""``seacd animate``: a run as a self-contained Meshcat HTML animation.

Simulates the scenario with the strategy, replays the trace into a Meshcat
recording (loopback only) and writes ``StaticHtml`` (:mod:`seacd_drake.report.animation`).
"""

from __future__ import annotations

import sys

from seacd_drake.cli.checks import integer, number, output_file, time_window
from seacd_drake.cli.common import (
    EXIT_OK,
    EXIT_RUN_FAILED,
    add_scenario_args,
    check_strategy,
    scenario_from_args,
)

#: default cap on window x fps: a 28 min animation at 60 fps, a page of ~200 MB
MAX_FRAMES = 100_000


def add_animate_parser(sub) -> None:

    p = sub.add_parser(
        "animate",
        help="a run as a 3-D animation in one HTML page (no server)",
        description="a run as a 3-D animation in one HTML page (opens in a browser, no server)",
    )
    add_scenario_args(p)
    p.add_argument("--out", required=True, metavar="FILE.html", help="page to write")
    p.add_argument(
        "--fps",
        type=number(ge=1.0, le=1000.0),
        default=60.0,
        help="frames per second, 1 to 1000 (default 60)",
    )
    p.add_argument(
        "--t-start",
        type=number(ge=0.0, unit="s"),
        default=None,
        help="start of the animated window, s, from 0 to the run's duration "
        "(default move_start - 0.3)",
    )
    p.add_argument(
        "--t-end",
        type=number(gt=0.0, unit="s"),
        default=None,
        help="end of the window, s, after --t-start; past the run's duration it "
        "is clipped to it (default move_start + 4, or the run's end)",
    )
    p.add_argument(
        "--max-frames",
        type=integer(ge=1, le=10_000_000),
        default=MAX_FRAMES,
        help=f"largest number of frames (window x fps) accepted, checked before the run "
        f"(default {MAX_FRAMES:,}: about 2 kB of page a frame)",
    )
    p.set_defaults(func=_cmd_animate)


def _cmd_animate(args) -> int:
    output_file("--out", args.out, (".html",))
    scenario = scenario_from_args(args)
    check_strategy(args.strategy)
    duration = scenario.simulation.duration
    t_end, clipped = time_window(args.t_start, args.t_end, duration)
    from seacd_drake.report.animation import frame_count, record_html, window
    from seacd_drake.simulation.experiment import simulate

    t0, t1 = window(scenario.move.move_start, duration, args.t_start, t_end)
    if args.t_start is not None and t_end is None and not t1 > args.t_start:
        raise ValueError(
            f"--t-start = {args.t_start:g} is not before the window's default "
            f"end ({t1:g} s, move_start + 4): give --t-end too"
        )
    frames = frame_count(t0, t1, args.fps)
    if frames > args.max_frames:
        raise ValueError(
            f"the window [{t0:g}, {t1:g}] s at --fps {args.fps:g} is {frames:,} frames: "
            f"accepted up to --max-frames {args.max_frames:,} (a shorter window, a lower "
            "--fps or a larger --max-frames)"
        )
    if clipped:
        print(f"seacd: {clipped}", file=sys.stderr)
    print(f"running {scenario.kind} / {args.strategy} ...", file=sys.stderr, flush=True)
    run = simulate(scenario, args.strategy)
    if run.status != "ok":
        print(f"seacd: run failed: {run.error}", file=sys.stderr)
        return EXIT_RUN_FAILED
    path, frames = record_html(run, args.out, fps=args.fps, t_start=args.t_start, t_end=t_end)
    print(f"wrote {path} ({frames} frames, {path.stat().st_size / 1e6:.1f} MB)", file=sys.stderr)
    print(path)
    return EXIT_OK
