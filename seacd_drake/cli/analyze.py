"""``seacd analyze``: modes and frequency responses of a scenario's plant.

Drake ``Linearize`` of the plant in slip with a fixed damping
(:mod:`seacd_drake.analysis.linearization`). A scenario that cannot be linearized
(Coulomb friction, free play) exits 2 with the reason.
"""

from __future__ import annotations

import sys


def add_analyze_parser(sub) -> None:
    from seacd_drake.cli.main import _add_scenario_args

    p = sub.add_parser("analyze", help="linearize the plant: modes and Bode plots")
    _add_scenario_args(p, strategy=False)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", help="Bode figure of several damping levels")
    p.set_defaults(func=_cmd_analyze)


def _fmt_eigen(z: complex) -> str:
    if abs(z.imag) < 1e-12 * max(1.0, abs(z.real)):
        return f"{z.real:.4g}"
    return f"{z.real:.4g} {'+' if z.imag >= 0 else '-'} {abs(z.imag):.4g}j"


def table(analysis) -> str:
    """Markdown table: one row per Bode level (scenario levels first)."""
    from seacd_drake.report.tables import markdown

    rows = []
    for level in analysis.bode:
        m = level.modes
        rows.append({
            "b": m.damping,
            "eig": ", ".join(_fmt_eigen(z) for z in m.eigenvalues),
            "wn": m.natural_frequency,
            "zeta": m.damping_ratio,
            "ew": level.error_peak.frequency,
            "eg": level.error_peak.gain,
            "aw": level.arm_peak.frequency,
            "ag": level.arm_peak.gain,
        })
    return markdown(rows, [
        ("b", "b (N·m·s/rad)"), ("eig", "eigenvalues (1/s)"), ("wn", "ωn (rad/s)"),
        ("zeta", "ζ"), ("ew", "error peak ω (rad/s)"), ("eg", "error peak gain"),
        ("aw", "arm peak ω (rad/s)"), ("ag", "arm peak (rad/N·m)"),
    ])


def _cmd_analyze(args) -> int:
    from seacd_drake.analysis.linearization import analyze
    from seacd_drake.cli.main import EXIT_OK, _scenario, print_json

    analysis = analyze(_scenario(args))
    if args.plot:
        from seacd_drake.report.frequency_plots import plot_bode

        print(f"wrote {plot_bode(analysis, args.plot)}", file=sys.stderr)
    if args.json:
        print_json(analysis.summary())
    else:
        print(table(analysis), end="")
    return EXIT_OK
