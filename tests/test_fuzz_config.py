"""Fuzzing the door: the YAML loader and the ``--set`` parser.

Random and malformed input (hypothesis) must end in a scenario or in a
one-line :class:`ConfigError` (a ``ValueError``): never another exception
(a traceback for the user), never a hang. Each call is timed; one that
takes longer than ``SLOW`` seconds counts as a hang (the loader does no
simulation, so everything it does is milliseconds of CPU).
"""

from __future__ import annotations

import time

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from seacd_drake.scenarios import (
    SCENARIOS,
    ConfigError,
    apply_overrides,
    field_index,
    parse_yaml,
)

#: CPU seconds (not wall: the machine may be shared) beyond which a call hangs
SLOW = 5.0
FUZZ = settings(
    max_examples=200,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
KINDS = sorted(SCENARIOS)
LEAVES = sorted({name for cls in SCENARIOS.values() for name in field_index(cls)})
PARTS = sorted({f for cls in SCENARIOS.values() for f in cls.__dataclass_fields__})


def door(call, *args):
    """Run ``call``; only ConfigError may escape; return the message or None."""
    start = time.process_time()
    try:
        call(*args)
        message = None
    except ConfigError as err:
        message = str(err)
        assert message and "\n" not in message, repr(message)
        assert len(message) < 2000, message[:200]
    assert time.process_time() - start < SLOW, "the door took too long"
    return message


scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**30), 10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=30),
    st.sampled_from(["1e6", "nan", "-inf", "0x10", "1_000", "true", "  5 ", "", "~"]),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=12,
)
keys = st.one_of(st.sampled_from(LEAVES + PARTS + ["kind"]), st.text(max_size=12))
mappings = st.recursive(
    st.dictionaries(keys, values, max_size=6),
    lambda inner: st.dictionaries(keys, st.one_of(values, inner), max_size=4),
    max_leaves=20,
)


@FUZZ
@given(kind=st.sampled_from(KINDS), text=st.text(max_size=300))
def test_random_text_as_yaml(kind, text):
    door(parse_yaml, kind, text)


@FUZZ
@given(kind=st.sampled_from(KINDS), data=mappings)
def test_random_mappings_as_yaml(kind, data):
    door(parse_yaml, kind, yaml.safe_dump(data, allow_unicode=True))


yaml_fragments = st.sampled_from(
    [
        "{",
        "}",
        "[",
        "]",
        ":",
        "- ",
        "? ",
        "&a ",
        "*a ",
        "!!python/object:os.system ",
        "!!binary ",
        "!!float ",
        "!!int ",
        "'",
        '"',
        "\t",
        "\n",
        "  ",
        "#",
        "%YAML 1.1\n",
        "---\n",
        "...\n",
        "<<: ",
        "b_high: ",
        "damper:\n  ",
        "1e400",
        ".nan",
        "0o17",
        "2001-02-30",
        "\x00",
        "\ufeff",
    ]
)


@FUZZ
@given(
    kind=st.sampled_from(KINDS),
    pieces=st.lists(st.one_of(yaml_fragments, st.text(max_size=5)), max_size=30),
)
def test_malformed_yaml_fragments(kind, pieces):
    door(parse_yaml, kind, "".join(pieces))


@FUZZ
@given(
    kind=st.sampled_from(KINDS),
    assignments=st.lists(
        st.one_of(
            st.text(max_size=40),
            st.builds(lambda k, v: f"{k}={v}", st.sampled_from(LEAVES), st.text(max_size=20)),
            st.builds(
                lambda k, v: f"{k}={v!r}",
                st.sampled_from(LEAVES),
                st.floats(allow_nan=True, allow_infinity=True),
            ),
        ),
        max_size=5,
    ),
)
def test_random_set_assignments(kind, assignments):
    door(apply_overrides, SCENARIOS[kind](), assignments)


@pytest.mark.parametrize(
    "text",
    [
        "a: &a [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
        + "".join(
            f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
            for p, c in zip("abcdefgh", "bcdefghi", strict=True)
        ),  # a billion laughs
        "[" * 20000,
        "b_high: " + "9" * 5000,
        "damper: " + "{b: " * 2000 + "1" + "}" * 2000,
    ],
    ids=["billion-laughs", "deep-list", "long-number", "deep-mapping"],
)
def test_pathological_yaml_ends_quickly(text):
    message = door(parse_yaml, "ideal", text)
    assert message is not None


def test_nonfinite_values_in_every_form_are_rejected():
    for text in ("Jl: .nan", "Jl: .inf", "Jl: -.inf", "Jl: nan", "Jl: 1e999", "Jl: '-inf'"):
        message = door(parse_yaml, "ideal", text)
        assert message is not None and "Jl" in message and "finite" in message, text
