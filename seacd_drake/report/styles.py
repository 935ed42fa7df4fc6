"""One look per strategy (colour, line style, marker), the same in every figure.

A reader who learns that bang-bang is the green dashed line with triangles
in one figure reads every other figure the same way. The built-in strategies
have fixed styles (Okabe-Ito colours, safe for colour-blind readers);
any other name (a plugin, a labelled variant) gets a deterministic style
picked from its name, so it too looks the same in every figure and run.

Overlap: the passive line is the widest and drawn lowest, the others
narrower, dashed or dotted and above it, so two identical curves (passive
and bang-bang on the impact scenario, where the damper never switches) both
stay visible.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import dataclass, replace

from matplotlib.colors import to_hex, to_rgb


@dataclass(frozen=True)
class StrategyStyle:
    """How one strategy is drawn: matplotlib keyword arguments."""

    color: str
    linestyle: str | tuple
    marker: str
    linewidth: float
    zorder: float

    def line(self) -> dict:
        """Keyword arguments of ``ax.plot`` for a line of this strategy."""
        return {
            "color": self.color,
            "linestyle": self.linestyle,
            "linewidth": self.linewidth,
            "zorder": self.zorder,
        }


#: the built-in strategies' styles
STRATEGY_STYLES: dict[str, StrategyStyle] = {
    "passive": StrategyStyle("#0072B2", "-", "o", 3.0, 2.0),
    "locked": StrategyStyle("#D55E00", "-.", "s", 1.6, 3.0),
    "bang-bang": StrategyStyle("#009E73", (0, (5, 2.5)), "^", 1.5, 4.0),
    "trajectory-aware": StrategyStyle("#CC79A7", (0, (1.2, 1.6)), "D", 1.9, 4.5),
    "clipped-lqr": StrategyStyle("#E69F00", (0, (6, 2, 1.5, 2)), "v", 1.5, 3.5),
    "mpc": StrategyStyle("#6A3D9A", (0, (8, 1.5, 1.5, 1.5, 1.5, 1.5)), "*", 1.4, 5.0),
}

#: what names outside the table draw from (by a hash of the name)
_FALLBACK_COLORS = (
    "#56B4E9",
    "#F0E442",
    "#8C564B",
    "#7F7F7F",
    "#17BECF",
    "#BCBD22",
    "#AA3377",
    "#332288",
)
_FALLBACK_LINES: tuple[str | tuple, ...] = ("-", "--", ":", "-.", (0, (3, 1, 1, 1)))
_FALLBACK_MARKERS = ("P", "X", "h", "<", ">", "p", "8", "d")


def base_strategy(name: str) -> str:
    """The strategy of a label such as ``"bang-bang [seed=1]"``."""
    return name.split(" [")[0].strip()


def strategy_style(name: str) -> StrategyStyle:
    """The style of strategy ``name`` (a variant label uses its strategy's);
    unknown names get a style fixed by the name (CRC-32, not Python's
    per-process ``hash``)."""
    base = base_strategy(name)
    if base in STRATEGY_STYLES:
        return STRATEGY_STYLES[base]
    h = zlib.crc32(base.encode())
    return StrategyStyle(
        _FALLBACK_COLORS[h % len(_FALLBACK_COLORS)],
        _FALLBACK_LINES[(h // 8) % len(_FALLBACK_LINES)],
        _FALLBACK_MARKERS[(h // 64) % len(_FALLBACK_MARKERS)],
        1.5,
        3.0,
    )


def _shade(color: str, fraction: float) -> str:
    """``color`` mixed with black (fraction < 0) or white (> 0)."""
    r, g, b = to_rgb(color)
    target = 1.0 if fraction > 0 else 0.0
    f = abs(fraction)
    return to_hex((r + (target - r) * f, g + (target - g) * f, b + (target - b) * f))


def styles_for(strategies: Sequence[str]) -> list[StrategyStyle]:
    """Styles of a figure's curves, one per entry of ``strategies``: each the
    strategy's style; a strategy that appears several times (seeds, gains)
    keeps its line style and marker, its repeats in darker to lighter shades
    of its colour so they stay apart."""
    counts: dict[str, int] = {}
    for s in strategies:
        counts[base_strategy(s)] = counts.get(base_strategy(s), 0) + 1
    seen: dict[str, int] = {}
    out = []
    for s in strategies:
        base = base_strategy(s)
        style = strategy_style(s)
        n, i = counts[base], seen.get(base, 0)
        seen[base] = i + 1
        if n > 1:
            style = replace(style, color=_shade(style.color, -0.35 + 0.9 * i / (n - 1)))
        out.append(style)
    return out
