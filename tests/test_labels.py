"""One label per metric key: the code's mapping is docs/metrics.md's."""

from __future__ import annotations

import re
from pathlib import Path

from seacd_drake.report import labels, tables
from seacd_drake.report.bench_plots import BAR_METRICS, DISTRIBUTION_METRICS

DOC = Path(__file__).resolve().parents[1] / "docs" / "metrics.md"
ROW = re.compile(r"^\| `([a-z_0-9]+)` \|.*\| ([^|]+) \|\s*$")


def _doc_labels() -> dict[str, str]:
    found = {}
    for line in DOC.read_text().splitlines():
        m = ROW.match(line)
        if m:
            found[m.group(1)] = m.group(2).strip()
    return found


def test_mapping_is_the_documented_label_column():
    doc = _doc_labels()
    assert len(doc) > 40  # the tables were parsed, not skipped
    assert labels.METRIC_LABELS == doc


def test_labels_are_unique():
    values = list(labels.METRIC_LABELS.values())
    assert len(values) == len(set(values))


def test_tables_and_figures_use_the_mapping():
    every = [*tables.METRIC_COLUMNS, *BAR_METRICS, *DISTRIBUTION_METRICS]
    from seacd_drake.studies import bench, compare
    from seacd_drake.studies.reproduce import impact, mr, testbed

    every += [
        *bench.EXTRA_TABLE_COLUMNS,
        *compare.EXTRA_COLUMNS,
        *impact.COLUMNS,
        *mr.STICK_COLUMNS,
        *testbed.SUMMARY,
    ]
    for key, header in every:
        if key in labels.METRIC_LABELS:
            assert header == labels.label(key), key
    # an unknown key (a plugin's metric) is its own label
    assert labels.label("plugin_metric_x") == "plugin_metric_x"
