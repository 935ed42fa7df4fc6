"""Bad input to `seacd sweep` is one line, in bounded time: a Dask address
that never speaks Dask, tls://, a YAML alias bomb or a spec nested 100,000
deep, bytes that are not UTF-8, a run list too large to build."""

from __future__ import annotations

import http.server
import socket
import threading
import time

import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

from seacd_drake.cli.main import main
from seacd_drake.scenarios import ConfigError, field_index, scenario_class
from seacd_drake.studies import sweep

TINY = {"duration": 1.6, "metrics_window": 0.5}


def _spec(grid=None):
    return sweep.parse_spec(
        {
            "scenario": "ideal",
            "strategies": ["passive"],
            "set": dict(TINY),
            "grid": grid or {"b_high": [10]},
        }
    )


@pytest.fixture
def silent_port():
    """A port on 127.0.0.1 that accepts connections and never says a word."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    held: list[socket.socket] = []
    stop = threading.Event()

    def accept():
        server.settimeout(0.2)
        while not stop.is_set():
            try:
                held.append(server.accept()[0])
            except OSError:
                pass

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    yield server.getsockname()[1]
    stop.set()
    thread.join()
    for conn in held:
        conn.close()
    server.close()


@pytest.fixture
def http_port():
    """An HTTP server on 127.0.0.1 (it answers Dask's bytes with a 400)."""

    class Quiet(http.server.BaseHTTPRequestHandler):
        def log_message(self, *args):
            pass

    server = http.server.HTTPServer(("127.0.0.1", 0), Quiet)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield server.server_address[1]
    server.shutdown()
    server.server_close()


@pytest.mark.parametrize("server", ["silent_port", "http_port"])
def test_a_port_that_never_speaks_dask_ends_in_one_line_naming_it(tmp_path, request, server):
    pytest.importorskip("distributed")
    address = f"tcp://127.0.0.1:{request.getfixturevalue(server)}"
    start = time.monotonic()
    with pytest.raises(ConfigError) as err:
        sweep.run_sweep(
            _spec(),
            tmp_path / "rows.csv",
            scheduler=address,
            scheduler_timeout_s=1.0,
            progress=False,
        )
    assert time.monotonic() - start < 8  # it hung for minutes before
    text = str(err.value)
    assert text.startswith(f"--scheduler {address}: ") and "\n" not in text
    assert not (tmp_path / "rows.csv").exists()


def test_the_probe_works_under_a_running_event_loop(silent_port):
    """As in a notebook: the probe runs its own loop in its own thread."""
    pytest.importorskip("distributed")
    import asyncio

    async def inside_a_loop():
        sweep.probe_scheduler(f"tcp://127.0.0.1:{silent_port}", 0.5)

    with pytest.raises(ConfigError, match="no Dask reply within 0.5 s"):
        asyncio.run(inside_a_loop())


def test_a_scheduler_without_workers_is_one_line_not_a_wait_forever(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=0, host="127.0.0.1", dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        start = time.monotonic()
        with pytest.raises(
            ConfigError, match=f"--scheduler {address}: no Dask worker joined within 1 s"
        ):
            sweep.run_sweep(
                _spec(),
                tmp_path / "rows.csv",
                scheduler=address,
                scheduler_timeout_s=1.0,
                progress=False,
            )
        assert time.monotonic() - start < 8


def test_a_real_scheduler_passes_the_probe():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=0, host="127.0.0.1", dashboard_address=None) as cluster:
        sweep.probe_scheduler(cluster.scheduler_address, 5.0)  # no error
        worker_free = cluster.scheduler_address
    with pytest.raises(ConfigError, match="cannot connect|no Dask reply"):
        sweep.probe_scheduler(worker_free, 1.0)  # closed: nothing listens now


@pytest.mark.parametrize(
    "address, message",
    [
        ("tls://127.0.0.1:8786", "tls:// needs TLS certificates"),
        ("tcp://127.0.0.1", "tcp://HOST:PORT with a port from 1 to 65535"),
        ("tcp://127.0.0.1:0", "port from 1 to 65535"),
        ("tcp://127.0.0.1:70000", "port from 1 to 65535"),
        ("tcp://host name:1", "tcp://HOST:PORT"),
        ("udp://x:1", "local or tcp://HOST:PORT"),
    ],
)
def test_scheduler_addresses_this_command_cannot_use_are_refused(address, message):
    pytest.importorskip("distributed")
    with pytest.raises(ConfigError, match=message.replace(".", r"\.")):
        sweep.check_scheduler(address)


def _bomb(where: str) -> str:
    """A billion-laughs spec: 9 levels of 9 aliases (9**9 leaves if expanded)."""
    levels = ["l0: &l0 [1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    for i in range(1, 10):
        levels.append(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]")
    body = {
        "grid": "grid: {b_high: *l9}",
        "set": "set: {b_high: *l9}\ngrid: {k: [80]}",
        "choices": "random: {count: 2, fields: {k: {choices: *l9}}}",
        "strategies": "strategies: *l9\ngrid: {k: [80]}",
        "scenario": "grid: {k: [80]}",
    }[where]
    scenario = "*l9" if where == "scenario" else "ideal"
    return (
        "description:\n"
        + "\n".join("  " + line for line in levels)
        + f"\nscenario: {scenario}\n{body}\n"
    )


@pytest.mark.parametrize("where", ["grid", "set", "choices", "strategies", "scenario"])
def test_a_yaml_alias_bomb_in_a_spec_is_one_line_in_bounded_time(tmp_path, where):
    path = tmp_path / "bomb.yaml"
    path.write_text(_bomb(where))
    start = time.monotonic()
    with pytest.raises(ConfigError) as err:
        sweep.load_spec(path)
    assert time.monotonic() - start < 5  # 1.3 s through the CLI; past 25 s before
    assert "\n" not in str(err.value) and len(str(err.value)) < 600
    assert "is not accepted" in str(err.value) or "is unknown" in str(err.value)


def test_a_spec_nested_100000_deep_is_one_line(tmp_path, capsys):
    path = tmp_path / "deep.yaml"
    path.write_text("scenario: ideal\ngrid: {b_high: " + "[" * 100_000 + "]" * 100_000 + "}\n")
    assert main(["sweep", str(path)]) == 2  # one parse: 100,000 levels take seconds
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nested too deeply" in err[0] and str(path) in err[0]


def test_a_spec_that_is_not_utf8_names_the_file_and_the_byte(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes(
        "scenario: ideal\ndescription: caf\u00e9\ngrid: {b_high: [1]}\n".encode("latin-1")
    )
    with pytest.raises(ConfigError, match=r"latin1\.yaml' is not UTF-8 text \(byte 32 is 0xe9\)"):
        sweep.load_spec(path)


def test_a_spec_with_a_bad_yaml_timestamp_is_one_line(tmp_path):
    path = tmp_path / "date.yaml"
    path.write_text("scenario: ideal\ndescription: 2026-13-45\ngrid: {b_high: [1]}\n")
    with pytest.raises(ConfigError, match="is not valid YAML"):
        sweep.load_spec(path)


def test_a_grid_too_large_is_refused_before_the_run_list_is_built(tmp_path):
    names = sorted(
        n for n, (_, f, tp) in field_index(scenario_class("ideal")).items() if tp is float
    )[:9]
    spec = _spec(grid={name: list(range(1, 11)) for name in names})
    start = time.monotonic()
    with pytest.raises(ConfigError) as err:
        sweep.run_sweep(spec, tmp_path / "rows.csv", workers=1, progress=False)
    assert time.monotonic() - start < 2
    text = str(err.value)
    assert f"{names[0]} (10 values) x " in text and "x 1 strategies = 1,000,000,000 runs" in text
    assert "over the cap of 100,000" in text and "--max-runs" in text
    assert not (tmp_path / "rows.csv").exists()
    assert sweep.count_runs(spec) == 10**9


def test_a_huge_count_times_a_grid_is_refused_and_the_cap_can_be_raised(tmp_path, capsys):
    data = {
        "scenario": "ideal",
        "strategies": ["passive", "bang-bang"],
        "grid": {"b_high": [10, 20, 30]},
        "random": {"count": 10**6, "seed": 1, "fields": {"k": {"scale": [0.9, 1.1]}}},
    }
    spec = sweep.parse_spec(data)
    with pytest.raises(
        ConfigError,
        match=r"b_high \(3 values\) x random count 1000000 x 2 "
        r"strategies = 6,000,000 runs",
    ):
        sweep.expand(spec)
    small = sweep.parse_spec({**data, "random": {**data["random"], "count": 2}})
    assert len(sweep.expand(small, max_runs=12)) == 12
    with pytest.raises(ConfigError, match="12 runs, over the cap of 11"):
        sweep.expand(small, max_runs=11)
    path = tmp_path / "spec.yaml"
    path.write_text(
        "scenario: ideal\nstrategies: [passive]\n"
        "set: {duration: 1.6, metrics_window: 0.5}\ngrid: {b_high: [10, 20]}\n"
    )
    assert main(["sweep", str(path), "--out", str(tmp_path / "r.csv"), "--max-runs", "1"]) == 2
    assert main(["sweep", str(path), "--out", str(tmp_path / "r.csv"), "--max-runs", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "over the cap of 1:" in err[0]
    assert "--max-runs = 0 is out of range: accepted >= 1" in err[1]


def test_a_key_given_twice_in_a_spec_is_refused_naming_both_lines(tmp_path):
    path = tmp_path / "twice.yaml"
    path.write_text("scenario: ideal\ngrid: {b_high: [10]}\nset:\n  k: 80\n  k: 90\n")
    with pytest.raises(
        ConfigError,
        match=r"twice\.yaml': 'k' is given twice in one mapping "
        r"\(lines 4 and 5\)",
    ):
        sweep.load_spec(path)
    path.write_text("scenario: ideal\ngrid: {b_high: [10]}\nscenario: mr\n")
    with pytest.raises(ConfigError, match=r"'scenario' is given twice .*lines 1 and 3"):
        sweep.load_spec(path)
    # a merged mapping's key may be overridden, as YAML intends
    path.write_text("scenario: ideal\nset: {<<: {k: 80, Jl: 5.0}, k: 90}\ngrid: {b_high: [10]}\n")
    assert dict(sweep.load_spec(path).fixed) == {"k": 90, "Jl": 5.0}


@pytest.mark.parametrize("workers", ["0", "-3", str(10**5)])
def test_workers_out_of_range_are_one_line(tmp_path, capsys, workers):
    import os

    spec = tmp_path / "spec.yaml"
    spec.write_text("scenario: ideal\nstrategies: [passive]\ngrid: {b_high: [10]}\n")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "r.csv"), "--workers", workers]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    most = 4 * (os.cpu_count() or 1)
    assert err == [
        f"seacd: error: --workers = {workers} is out of range: accepted 1 to {most} (4 per core)"
    ]
    assert not (tmp_path / "r.csv").exists()


@pytest.mark.parametrize(
    "plot, message",
    [
        ("box.xyz", "is not accepted: a file name ending in "),
        ("folder.png", "is a folder: expected a file"),
        ("file/box.png", "is not a folder"),
        ("/proc/seacd/box.png", "cannot be created: "),
    ],
)
def test_a_bad_plot_path_is_one_line_before_anything_runs(tmp_path, capsys, plot, message):
    (tmp_path / "folder.png").mkdir()
    (tmp_path / "file").write_text("x")
    spec = tmp_path / "spec.yaml"
    spec.write_text("scenario: ideal\nstrategies: [passive]\ngrid: {b_high: [10]}\n")
    out = tmp_path / "rows.csv"
    plot_path = plot if plot.startswith("/") else str(tmp_path / plot)
    assert main(["sweep", str(spec), "--out", str(out), "--plot", plot_path]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and "--plot" in err[0]
    assert not out.exists()  # refused before the first run


def test_a_good_plot_path_is_left_as_it_was(tmp_path):
    from seacd_drake.cli.checks import FIGURE_SUFFIXES, output_file

    assert (
        output_file("--plot", tmp_path / "new" / "box.png", FIGURE_SUFFIXES)
        == tmp_path / "new" / "box.png"
    )
    assert not (tmp_path / "new" / "box.png").exists()
    (tmp_path / "old.png").write_bytes(b"png")
    output_file("--plot", tmp_path / "old.png", FIGURE_SUFFIXES)
    assert (tmp_path / "old.png").read_bytes() == b"png"


@pytest.mark.parametrize(
    "random, message",
    [
        ({"b_high": {"range": [1, 10**400]}}, "range = [1, 1000"),
        ({"b_high": {"integers": [1, 10**400]}}, "integers = [1, 1000"),
        ({"b_high": {"log_range": [10**400, 10**401]}}, "log_range = [1000"),
    ],
)
def test_integers_past_float_range_in_a_spec_are_one_line(random, message):
    with pytest.raises(ConfigError, match=r"random field b_high: " + message.replace("[", r"\[")):
        sweep.parse_spec({"scenario": "ideal", "random": {"count": 2, "fields": random}})


def test_a_bad_fixed_value_names_the_spec_file(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text("scenario: ideal\nset: {b_high: 1" + "0" * 400 + "}\ngrid: {k: [80]}\n")
    with pytest.raises(ConfigError, match=r"big\.yaml': set: b_high = inf is not accepted"):
        sweep.load_spec(path)


# ------------------------------------------------- fuzz (hypothesis)


FUZZ = settings(
    max_examples=100,
    deadline=None,
    derandomize=True,
    database=None,
    phases=(Phase.explicit, Phase.generate),
    suppress_health_check=[HealthCheck.too_slow],
)
NAMES = st.sampled_from(
    [
        "b_high",
        "k",
        "Jl",
        "duration",
        "seed",
        "integrator",
        "nope",
        "",
        "passive",
        "bang-bang",
        "all",
        "ideal",
        "mr",
        "range",
        "scale",
        "log_range",
        "integers",
        "choices",
        "count",
        "fields",
    ]
)
SCALAR = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**30), 10**400),
    st.floats(allow_nan=True, allow_infinity=True),
    NAMES,
    st.text(max_size=8),
)
VALUE = st.recursive(
    SCALAR,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(NAMES, inner, max_size=4)),
    max_leaves=12,
)
FIELD = st.sampled_from(["b_high", "k", "Jl", "duration", "seed", "integrator"])
STRATEGY_LIST = st.lists(
    st.sampled_from(["passive", "bang-bang", "locked"]), min_size=1, max_size=2, unique=True
)
DIST = st.one_of(
    st.dictionaries(NAMES, VALUE, max_size=2),
    st.fixed_dictionaries({"range": st.lists(SCALAR, max_size=3)}),
    st.fixed_dictionaries({"choices": st.lists(VALUE, min_size=1, max_size=3)}),
)
#: near-valid specs more often than not, each part sometimes anything at all
SPEC = st.fixed_dictionaries(
    {
        "scenario": st.one_of(st.just("ideal"), st.just("ideal"), VALUE),
        "strategies": st.one_of(STRATEGY_LIST, STRATEGY_LIST, VALUE),
    },
    optional={
        "set": st.one_of(st.dictionaries(FIELD, SCALAR, max_size=2), VALUE),
        "grid": st.one_of(
            st.dictionaries(FIELD, st.lists(SCALAR, min_size=1, max_size=3), max_size=2),
            st.dictionaries(NAMES, VALUE, max_size=2),
        ),
        "random": st.one_of(
            st.fixed_dictionaries(
                {
                    "count": st.one_of(st.integers(-2, 5), VALUE),
                    "fields": st.dictionaries(FIELD, DIST, max_size=2),
                },
                optional={"seed": st.one_of(st.integers(-1, 10**30), VALUE)},
            ),
            VALUE,
        ),
        "description": VALUE,
    },
)


@FUZZ
@given(data=SPEC)
def test_any_spec_data_is_accepted_or_one_config_error(data):
    """Whatever a YAML file can hold, parse_spec returns a spec or raises a
    one-line ConfigError (no TypeError, KeyError, OverflowError...), and an
    accepted spec expands to runs (or is refused by the size cap)."""
    try:
        spec = sweep.parse_spec(data, "'fuzz.yaml'")
    except ConfigError as err:
        assert "\n" not in str(err) and str(err).startswith("sweep spec 'fuzz.yaml': ")
        return
    try:
        assert len(sweep.expand(spec, max_runs=2000)) == sweep.count_runs(spec)
    except ConfigError as err:
        assert "over the cap" in str(err)
