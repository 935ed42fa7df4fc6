"""Fuzzing the command line: random option values on every command end in
exit 0 (a valid value; the run itself is stubbed out) or exit 2 with one line
on stderr naming the option or field, never a traceback (hypothesis, bounded
examples so the suite stays fast)."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import seacd_drake.simulation.experiment as experiment
from seacd_drake.cli.main import main
from seacd_drake.scenarios import field_index, scenario_class

FUZZ = settings(
    max_examples=120,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
FIELDS = sorted(field_index(scenario_class("ideal")))
#: texts a user might type: numbers of every size and sign, words, junk
VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-(10**500), max_value=10**500).map(str),
    st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=12),
    st.sampled_from(["", " ", "1e-324", "5_0", "0x10", "true", "nan", "-inf", "1e309"]),
)


class _StubError(Exception):
    """Raised by the stubbed simulation: the arguments were accepted."""


@pytest.fixture
def no_simulation(monkeypatch):
    def refuse(*args, **kwargs):
        raise _StubError

    monkeypatch.setattr(experiment, "simulate", refuse)


def _outcome(argv, capsys) -> tuple[int | str, list[str]]:
    try:
        code = main(argv)
    except _StubError:
        code = "accepted"
    return code, capsys.readouterr().err.strip().splitlines()


@FUZZ
@given(name=st.sampled_from(FIELDS), value=VALUES)
def test_any_set_value_is_accepted_or_one_line_naming_the_field(name, value, capsys, no_simulation):
    code, err = _outcome(["run", "--scenario", "ideal", "--set", f"{name}={value}"], capsys)
    if code == "accepted":
        return
    assert code == 2, err
    assert len(err) == 1 and name in err[0] and "Traceback" not in err[0], err


OPTIONS = [
    (["animate", "--out", "a.html", "--fps"], "--fps"),
    (["animate", "--out", "a.html", "--t-start"], "--t-start"),
    (["diagram", "--out", "d.dot", "--depth"], "--depth"),
    (["bench", "--out", "b", "--workers"], "--workers"),
    (["optimal", "--step"], "--step"),
    (["compare", "--optimal-step"], "--optimal-step"),
]


@FUZZ
@given(option=st.sampled_from(OPTIONS), value=VALUES)
def test_any_option_value_is_accepted_or_one_line_naming_the_option(
    option, value, capsys, no_simulation, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    argv, name = option
    code, err = _outcome([*argv, value], capsys)
    if code == "accepted" or code == 0:
        return
    assert code == 2, err
    assert len(err) == 1 and name in err[0] and "Traceback" not in err[0], err
