"""``seacd fields``: every ``--set`` field of a scenario, with its default,
unit, accepted range and meaning (read from the field metadata that the
checks use, so the list cannot drift from what is accepted)."""

from __future__ import annotations

import argparse
from typing import Any

from seacd_drake.cli.common import (
    DEFAULT_SCENARIO,
    EXIT_OK,
    choices_text,
    print_json,
    resolve_selection,
)


def add_fields_parser(sub) -> None:
    p = sub.add_parser(
        "fields",
        help="every --set field of a scenario: default, unit, range, meaning",
        description="list every --set field of a scenario: default, unit, accepted range, meaning",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=choices_text("scenario"),
    )
    p.add_argument(
        "--scenario",
        default=None,
        metavar="NAME",
        help=f"scenario (listed below; default {DEFAULT_SCENARIO})",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_fields)


def _accepted(tp: Any, meta: dict) -> str:
    """The accepted values of a field, without its unit."""
    from seacd_drake.scenarios import describe_range

    if meta.get("choices"):
        return describe_range(meta)
    if tp is bool:
        return "true or false"
    if tp is str:
        return "text"
    text = describe_range({**meta, "unit": ""})
    return f"an integer, {text}" if tp is int else text


def field_rows(kind: str) -> list[dict[str, Any]]:
    """One dict per leaf field of scenario ``kind``, in declaration order."""
    from seacd_drake.scenarios import leaf_fields, scenario_class

    cls = scenario_class(kind)
    defaults = cls()
    rows = []
    for name, path, f, tp in leaf_fields(cls):
        value: Any = defaults
        for part in path:
            value = getattr(value, part)
        rows.append(
            {
                "name": name,
                "part": ".".join(path[:-1]),
                "default": value,
                "unit": f.metadata.get("unit", ""),
                "accepted": _accepted(tp, f.metadata),
                "doc": f.metadata.get("doc", ""),
            }
        )
    return rows


def _shown(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return f"{value:g}" if isinstance(value, float) else str(value)


def _cell(text: str) -> str:
    """Markdown table cell text: a ``|`` (as in ``|e|``) escaped."""
    return str(text).replace("|", "\\|")


def _cmd_fields(args: argparse.Namespace) -> int:
    resolve_selection(args)
    rows = field_rows(args.scenario)
    if args.json:
        print_json({"scenario": args.scenario, "fields": rows})
        return EXIT_OK
    from seacd_drake.report.tables import markdown

    table = [
        {
            key: _cell(value)
            for key, value in {
                **r,
                "default": _shown(r["default"]),
                "unit": r["unit"] or "-",
            }.items()
        }
        for r in rows
    ]
    print(
        f"--set fields of scenario {args.scenario!r} (SI units and radians; names "
        f"ending in _deg are degrees):\n"
    )
    print(
        markdown(
            table,
            [
                ("name", "field"),
                ("default", "default"),
                ("unit", "unit"),
                ("accepted", "accepted"),
                ("doc", "meaning"),
            ],
        ),
        end="",
    )
    return EXIT_OK
