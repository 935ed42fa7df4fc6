"""The modes table of ``seacd analyze``: one row per damping level of a
linearized plant (eigenvalues, natural frequency, damping ratio, Bode peaks)."""

from __future__ import annotations

from seacd_drake.report.tables import markdown


def _fmt_eigen(z: complex) -> str:
    if abs(z.imag) < 1e-12 * max(1.0, abs(z.real)):
        return f"{z.real:.4g}"
    return f"{z.real:.4g} {'+' if z.imag >= 0 else '-'} {abs(z.imag):.4g}j"


def modes_markdown(analysis) -> str:
    """Markdown table: one row per Bode level (scenario levels first)."""
    rows = []
    for level in analysis.bode:
        m = level.modes
        rows.append(
            {
                "b": m.damping,
                "eig": ", ".join(_fmt_eigen(z) for z in m.eigenvalues),
                "wn": m.natural_frequency,
                "zeta": m.damping_ratio,
                "ew": level.error_peak.frequency,
                "eg": level.error_peak.gain,
                "aw": level.arm_peak.frequency,
                "ag": level.arm_peak.gain,
            }
        )
    return markdown(
        rows,
        [
            ("b", "b (N·m·s/rad)"),
            ("eig", "eigenvalues (1/s)"),
            ("wn", "ωn (rad/s)"),
            ("zeta", "ζ"),
            ("ew", "error peak ω (rad/s)"),
            ("eg", "error peak gain"),
            ("aw", "arm peak ω (rad/s)"),
            ("ag", "arm peak (rad/N·m)"),
        ],
    )
