"""The Python package `nose_gear_shimmy` (crates/python) against the `shimmy` command line.

Every number the package returns must be the double the CLI prints (compared as the bits
of float64, so -0.0 and NaN count too), its tables must be the CLI's CSV text byte for byte,
a bad parameter must raise ValueError with the CLI's message, and a computation must
release the GIL.

Needs the package built into the environment (tests/run_all.sh does it:
`maturin build --release -m crates/python/Cargo.toml` and `pip install` of the wheel).
"""
import csv
import io
import json
import math
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

try:
    import nose_gear_shimmy as ngs
    _IMPORT_ERROR = None
except ImportError as e:  # reported by each test, not as a collection error
    ngs = None
    _IMPORT_ERROR = e


@pytest.fixture(autouse=True)
def _package():
    if ngs is None:
        pytest.fail(
            f"nose_gear_shimmy is not installed ({_IMPORT_ERROR}): build it with "
            "`.venv/bin/maturin build --release -m crates/python/Cargo.toml --out target/python-wheel` "
            "and `pip install target/python-wheel/*.whl` (tests/run_all.sh does both)",
            pytrace=False,
        )


def run_cli(shimmy, *args, expect=0):
    r = subprocess.run([shimmy, *args], capture_output=True, text=True, timeout=300)
    assert r.returncode == expect, f"shimmy {' '.join(args)}: exit {r.returncode}\n{r.stderr}"
    return r


def cli_error(shimmy, *args):
    """The one-line message the CLI prints for a refused command (without 'error: ')."""
    r = subprocess.run([shimmy, *args], capture_output=True, text=True, timeout=60)
    assert r.returncode != 0, f"shimmy {' '.join(args)} was expected to fail"
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("error: "), r.stderr
    return line[len("error: "):]


def bits(values):
    return np.asarray(values, dtype=np.float64).view(np.uint64)


def assert_same_doubles(actual, expected, what):
    a, e = bits(actual), bits(expected)
    assert a.shape == e.shape, f"{what}: {a.shape} values against the CLI's {e.shape}"
    differ = np.nonzero(a != e)[0]
    assert differ.size == 0, (
        f"{what}: {differ.size} values differ from the CLI's, first at row {differ[0]}: "
        f"{float.hex(float(np.asarray(actual)[differ[0]]))} against "
        f"{float.hex(float(np.asarray(expected)[differ[0]]))}"
    )


def parse_csv(text):
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], rows[1:]


def assert_table_matches_csv(table, text, what):
    """Each column of the package's table is the CLI CSV's column: texts equal, numbers
    the same doubles (an empty cell is NaN)."""
    header, rows = parse_csv(text)
    assert list(table) == header, what
    for i, name in enumerate(header):
        cells = [r[i] for r in rows]
        column = table[name]
        if isinstance(column, list):
            assert column == cells, f"{what}: column {name}"
        elif column.dtype == np.bool_:
            assert column.tolist() == [c == "true" for c in cells], f"{what}: column {name}"
        elif column.dtype == np.int64:
            assert column.tolist() == [int(c) for c in cells], f"{what}: column {name}"
        else:
            expected = [float(c) if c else math.nan for c in cells]
            assert_same_doubles(column, expected, f"{what}: column {name}")


# ---------------------------------------------------------------------------------------
# simulate

SIMULATIONS = [
    (["--speed", "30", "--duration", "0.5"], dict(speed=30, duration=0.5)),
    (
        ["--tyre", "von-schlippe", "--speed-ramp", "10:40", "--duration", "1",
         "--set", "vonSchlippeKinematics=2", "--set", "cvs=9e5"],
        dict(tyre="von-schlippe", speed_ramp=(10, 40), duration=1.0,
             set={"vonSchlippeKinematics": 2, "cvs": 9e5}),
    ),
    (
        ["--tyre", "magic-formula", "--speed", "25", "--duration", "0.4", "--psi0-deg", "3",
         "--load", "8000", "--output-interval", "0.002", "--set", "sigma=0.25", "--set", "c=5"],
        dict(tyre=3, speed=25, duration=0.4, psi0_deg=3, load=8000, output_interval=0.002,
             set=["sigma=0.25", "c=5"]),
    ),
]


@pytest.mark.parametrize("cli,kwargs", SIMULATIONS, ids=["somieski", "von-schlippe-ramp", "magic-formula"])
def test_simulate_equals_the_cli_to_the_last_bit(shimmy, tmp_path, cli, kwargs):
    out = tmp_path / "run.csv"
    run_cli(shimmy, "simulate", *cli, "--csv", str(out))
    header, rows = parse_csv(out.read_text())
    got = ngs.simulate(**kwargs)
    assert list(got) == header == ["time", "psi", "psiDot", "y", "alpha", "Fy", "Mz"]
    for i, name in enumerate(header):
        assert got[name].dtype == np.float64
        assert_same_doubles(got[name], [float(r[i]) for r in rows], f"simulate {name}")


def test_simulate_with_coupling_inputs_equals_the_cli_to_the_last_bit(shimmy, tmp_path):
    out = tmp_path / "coupled.csv"
    run_cli(shimmy, "simulate", "--speed", "20", "--duration", "0.5", "--input", "vLat=0.3",
            "--input", "steeringAngle=0:0.05", "--input", "yawRate=0.1", "--csv", str(out))
    header, rows = parse_csv(out.read_text())
    got = ngs.simulate(speed=20, duration=0.5,
                       inputs={"vLat": 0.3, "steeringAngle": (0.0, 0.05), "yawRate": 0.1})
    assert list(got) == header == ["time", "psi", "psiDot", "y", "alpha", "Fy", "Mz",
                                   "FxAirframe", "FyAirframe", "MzAirframe"]
    for i, name in enumerate(header):
        assert_same_doubles(got[name], [float(r[i]) for r in rows], f"coupled {name}")
    # The loads on the airframe are the side force turned through psi.
    np.testing.assert_allclose(got["FyAirframe"], got["Fy"] * np.cos(got["psi"]), rtol=1e-12, atol=1e-9)
    with pytest.raises(ValueError, match="unknown input 'yaw'"):
        ngs.simulate(speed=20, duration=0.1, inputs={"yaw": 1.0})


def test_simulate_as_a_data_frame():
    import pandas as pd
    arrays = ngs.simulate(speed=30, duration=0.2)
    frame = ngs.simulate(speed=30, duration=0.2, output="frame")
    assert isinstance(frame, pd.DataFrame)
    assert list(frame.columns) == list(arrays)
    for name, values in arrays.items():
        assert_same_doubles(frame[name].to_numpy(), values, f"frame {name}")


# ---------------------------------------------------------------------------------------
# hopf, bifurcation, onset_curve

HOPF_CASES = [
    ([], {}),
    (["--tyre", "von-schlippe"], dict(tyre="von-schlippe")),
    (["--tyre", "von-schlippe", "--set", "vonSchlippeKinematics=2"],
     dict(tyre="von-schlippe", set={"vonSchlippeKinematics": 2})),
    (["--set", "b1=1e5", "--set", "b2=0", "--set", "b3=0"], dict(set={"b1": 1e5, "b2": 0, "b3": 0})),
    (["--tyre", "von-schlippe", "--set", "b1=1e5", "--set", "b2=0", "--set", "b3=0"],
     dict(tyre=2, set={"b1": 1e5, "b2": 0, "b3": 0})),
    (["--tyre", "magic-formula", "--from", "5", "--to", "60", "--load", "7000"],
     dict(tyre="magic-formula", speed_from=5, speed_to=60, load=7000)),
]


@pytest.mark.parametrize("cli,kwargs", HOPF_CASES)
def test_hopf_equals_the_cli_json(shimmy, cli, kwargs):
    expected = json.loads(run_cli(shimmy, "hopf", "--json", *cli).stdout)
    got = ngs.hopf(**kwargs)
    assert got == expected
    # `==` on floats is exact; the bits too (no -0.0 against 0.0):
    for key in ("hopf_speed", "omega", "frequency_hz", "first_lyapunov"):
        if expected[key] is not None:
            assert float.hex(got[key]) == float.hex(expected[key])


BIFURCATIONS = [
    (["--from", "5", "--to", "40"], dict(speed_from=5, speed_to=40)),
    (["--tyre", "von-schlippe", "--from", "15", "--to", "40", "--harmonics", "8"],
     dict(tyre="von-schlippe", speed_from=15, speed_to=40, harmonics=8)),
    (["--tyre", "von-schlippe", "--method", "sweep", "--from", "15", "--to", "30", "--step", "5",
      "--settle", "1"],
     dict(tyre="von-schlippe", method="sweep", speed_from=15, speed_to=30, step=5, settle=1)),
]


@pytest.mark.parametrize("cli,kwargs", BIFURCATIONS, ids=["continuation", "harmonic-balance", "sweep"])
def test_bifurcation_equals_the_cli_csv(shimmy, tmp_path, cli, kwargs):
    out = tmp_path / "b.csv"
    run_cli(shimmy, "bifurcation", *cli, "--csv", str(out))
    text = out.read_text()
    assert ngs.bifurcation(**kwargs, output="csv") == text
    assert_table_matches_csv(ngs.bifurcation(**kwargs), text, "bifurcation")


def test_onset_curve_equals_the_cli_csv(shimmy, tmp_path):
    out = tmp_path / "o.csv"
    run_cli(shimmy, "onset-curve", "--tyre", "von-schlippe", "--param", "cvs", "--from", "5e5",
            "--to", "2e6", "--points", "20", "--csv", str(out))
    kwargs = dict(tyre="von-schlippe", param="cvs", param_from=5e5, param_to=2e6, points=20)
    text = out.read_text()
    assert ngs.onset_curve(**kwargs, output="csv") == text
    table = ngs.onset_curve(**kwargs)
    assert list(table)[:1] == ["cvs"]
    assert_table_matches_csv(table, text, "onset_curve")


# ---------------------------------------------------------------------------------------
# study

STUDY_DESIGN_CLI = ["--vary", "sigma=0.25:0.35", "--vary", "cvs=1e6:1.5e6", "--samples", "12",
                    "--design", "lhs", "--seed", "7", "--tyre", "von-schlippe",
                    "--set", "vonSchlippeKinematics=2", "--from", "5", "--to", "80"]
STUDY_DESIGN = dict(vary={"sigma": (0.25, 0.35), "cvs": (1e6, 1.5e6)}, samples=12, design="lhs",
                    seed=7, tyre="von-schlippe", set={"vonSchlippeKinematics": 2},
                    speed_from=5, speed_to=80)


def test_study_of_a_design_equals_the_cli_csv(shimmy, tmp_path):
    out = tmp_path / "s.csv"
    run_cli(shimmy, "study", *STUDY_DESIGN_CLI, "--out", str(out))
    text = out.read_text()
    assert ngs.study(**STUDY_DESIGN, output="csv") == text
    assert_table_matches_csv(ngs.study(**STUDY_DESIGN), text, "study")


def test_study_with_amplitudes_equals_the_cli_csv(shimmy, tmp_path):
    out = tmp_path / "a.csv"
    run_cli(shimmy, "study", "--vary", "sigma=0.25:0.35:3", "--design", "grid",
            "--amplitude-at", "25,30", "--out", str(out))
    text = out.read_text()
    kwargs = dict(vary={"sigma": (0.25, 0.35, 3)}, design="grid", amplitude_at=[25, 30])
    assert ngs.study(**kwargs, output="csv") == text
    assert_table_matches_csv(ngs.study(**kwargs), text, "study amplitudes")


CASES_CSV = """tyre,sigma,c,e
somieski,0.3,,
von-schlippe,0.25,5,0.12
2,,,0.08
magic-formula,0.3,20,
somieski,-1,,
"""


def test_study_of_a_table_equals_the_cli_csv(shimmy, tmp_path):
    import pandas as pd
    cases = tmp_path / "cases.csv"
    cases.write_text(CASES_CSV)
    out = tmp_path / "s.csv"
    run_cli(shimmy, "study", "--cases", str(cases), "--out", str(out))
    text = out.read_text()
    assert ngs.study(cases, output="csv") == text
    assert ngs.study(str(cases), output="csv") == text
    table = ngs.study(cases)
    assert_table_matches_csv(table, text, "study table")
    assert table["status"][-1] == "invalid" and "'sigma' = -1" in table["reason"][-1]
    # The same cases in memory: a list of dicts (a missing key keeps the base value) ...
    dicts = [
        {"tyre": "somieski", "sigma": 0.3},
        {"tyre": "von-schlippe", "sigma": 0.25, "c": 5, "e": 0.12},
        {"tyre": 2, "e": 0.08},
        {"tyre": "magic-formula", "sigma": 0.3, "c": 20},
        {"tyre": "somieski", "sigma": -1},
    ]
    assert ngs.study(dicts, output="csv") == text
    # ... a pandas DataFrame (NaN keeps the base value) and a dict of columns.
    frame = pd.read_csv(io.StringIO(CASES_CSV), dtype={"tyre": object})
    assert ngs.study(frame, output="csv") == text
    columns = {name: frame[name].tolist() for name in frame.columns}
    assert ngs.study(columns, output="csv") == text
    result = ngs.study(frame, output="frame")
    assert isinstance(result, pd.DataFrame) and list(result.columns) == parse_csv(text)[0]
    assert result["case"].dtype == np.int64


def test_design_cases_are_the_studys_cases():
    design = ngs.design_cases(STUDY_DESIGN["vary"], samples=12, design="lhs", seed=7)
    table = ngs.study(**STUDY_DESIGN)
    for name in ("sigma", "cvs"):
        assert_same_doubles(design[name], table[name], f"design {name}")
    kwargs = {k: v for k, v in STUDY_DESIGN.items() if k not in ("vary", "samples", "design", "seed")}
    assert ngs.study(design, **kwargs, output="csv") == ngs.study(**STUDY_DESIGN, output="csv")
    # A chunk keeps its cases' numbers:
    chunk = {name: values[4:8] for name, values in design.items()}
    part = ngs.study(chunk, first_case=5, **kwargs)
    assert part["case"].tolist() == [5, 6, 7, 8]
    assert part["hopf_points"] == table["hopf_points"][4:8]


# ---------------------------------------------------------------------------------------
# errors

def test_a_parameter_out_of_range_raises_the_clis_message(shimmy):
    expected = cli_error(shimmy, "simulate", "--speed", "30", "--set", "sigma=-1")
    assert expected == "parameter 'sigma' = -1 is invalid: it must be finite and in [0.0001, 5] m"
    for call in (
        lambda: ngs.simulate(speed=30, set={"sigma": -1}),
        lambda: ngs.hopf(set={"sigma": -1}),
        lambda: ngs.bifurcation(speed_from=5, speed_to=40, set={"sigma": -1}),
        lambda: ngs.onset_curve(param="cvs", param_from=5e5, param_to=1e6, set={"sigma": -1}),
        lambda: ngs.study(vary={"c": (5, 10)}, samples=2, set={"sigma": -1}),
    ):
        with pytest.raises(ValueError) as e:
            call()
        assert str(e.value) == expected


@pytest.mark.parametrize("cli,call", [
    (["hopf", "--set", "sgma=1"], lambda: ngs.hopf(set={"sgma": 1})),
    (["hopf", "--set", "tyreModel=9"], lambda: ngs.hopf(set={"tyreModel": 9})),
    (["hopf", "--set", "cvs=abc"], lambda: ngs.hopf(set={"cvs": "abc"})),
    (["hopf", "--set", "Iz=0"], lambda: ngs.hopf(set=["Iz=0"])),
    (["simulate", "--speed", "30", "--set", "kappa=1e9"], lambda: ngs.simulate(speed=30, set={"kappa": 1e9})),
])
def test_model_parameter_messages_are_the_clis(shimmy, cli, call):
    expected = cli_error(shimmy, *cli)
    with pytest.raises(ValueError) as e:
        call()
    assert str(e.value) == expected


@pytest.mark.parametrize("cli,call,renamed", [
    (["simulate", "--speed", "-5"], lambda: ngs.simulate(speed=-5), [("--speed", "speed")]),
    (["simulate", "--speed-ramp", "10:-1"], lambda: ngs.simulate(speed_ramp=(10, -1)),
     [("--speed-ramp", "speed_ramp")]),
    (["simulate", "--speed", "30", "--duration", "-1"], lambda: ngs.simulate(speed=30, duration=-1), []),
    (["hopf", "--from", "0"], lambda: ngs.hopf(speed_from=0), [("--from", "speed_from"), ("--to", "speed_to")]),
    (["bifurcation", "--from", "40", "--to", "5"], lambda: ngs.bifurcation(speed_from=40, speed_to=5),
     [("--from", "speed_from"), ("--to", "speed_to")]),
    (["bifurcation", "--from", "5", "--to", "40", "--harmonics", "0"],
     lambda: ngs.bifurcation(speed_from=5, speed_to=40, harmonics=0), [("--harmonics", "harmonics")]),
    (["onset-curve", "--param", "tyreModel", "--from", "1", "--to", "2"],
     lambda: ngs.onset_curve(param="tyreModel", param_from=1, param_to=2), [("--set", "set=")]),
    (["study", "--vary", "sigma=0.4:0.2", "--samples", "3"],
     lambda: ngs.study(vary="sigma=0.4:0.2", samples=3), [("--vary", "vary")]),
    (["study", "--vary", "sigma=0.2:0.4"], lambda: ngs.study(vary={"sigma": (0.2, 0.4)}),
     [("--design", "design"), ("--samples", "samples")]),
    (["study", "--vary", "sigma=0.2:0.4", "--samples", "3", "--amplitude-at", "900"],
     lambda: ngs.study(vary="sigma=0.2:0.4", samples=3, amplitude_at=[900]), [("--amplitude-at", "amplitude_at")]),
])
def test_option_messages_are_the_clis_with_the_keyword_named(shimmy, cli, call, renamed):
    expected = cli_error(shimmy, *cli)
    for option, keyword in renamed:
        expected = expected.replace(option, keyword)
    assert "--" not in expected, expected
    with pytest.raises(ValueError) as e:
        call()
    assert str(e.value) == expected


def test_bad_cases_in_memory_name_the_case_and_column():
    with pytest.raises(ValueError, match=r"^cases: case 2, column 'sigma': 'abc' is not a number$"):
        ngs.study([{"sigma": 0.3}, {"sigma": "abc"}])
    with pytest.raises(ValueError, match=r"^cases: case 1, column 'tyre': 'tyrex' is not a tyre model"):
        ngs.study([{"tyre": "tyrex"}])
    with pytest.raises(ValueError, match=r"^cases: column 'sgma' is neither 'tyre' nor a parameter: unknown parameter 'sgma'"):
        ngs.study({"sgma": [0.3]})
    with pytest.raises(ValueError, match="cases cannot be combined with vary"):
        ngs.study([{"sigma": 0.3}], vary="sigma=0.2:0.4")
    with pytest.raises(ValueError, match=r"^unknown tyre model 'pirelli'"):
        ngs.hopf(tyre="pirelli")
    with pytest.raises(ValueError, match="threads must be between 1 and 1024, got 0"):
        ngs.study(vary="sigma=0.2:0.4", samples=2, threads=0)
    with pytest.raises(TypeError):
        ngs.simulate(speed="fast")
    with pytest.raises(ValueError, match="more than 20000000"):
        ngs.simulate(speed=30, duration=1e6, output_interval=1e-3)


def test_a_failed_computation_is_a_computation_error(shimmy):
    # Stable throughout 1-10 m/s: no branch to follow (the CLI's exit code 1).
    r = subprocess.run([shimmy, "bifurcation", "--from", "1", "--to", "10"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 1
    expected = r.stderr.strip().splitlines()[-1][len("error: "):]
    with pytest.raises(ngs.ComputationError) as e:
        ngs.bifurcation(speed_from=1, speed_to=10)
    assert str(e.value) == expected
    assert isinstance(e.value, RuntimeError)


# ---------------------------------------------------------------------------------------
# the GIL

def progress_inside(call):
    """Runs `call` while a pure-Python thread records the times it runs at; returns how
    many of those fall in the middle 80 % of the call. With the GIL held by the call no
    Python thread runs then (whatever the machine's load), so this is 0; with the GIL
    released the thread runs throughout."""
    stamps, stop = [], threading.Event()

    def spin():
        n = 0
        while not stop.is_set():
            n += 1
            if n % 256 == 0:
                stamps.append(time.perf_counter())

    t = threading.Thread(target=spin)
    t.start()
    while not stamps:
        time.sleep(0.001)
    t0 = time.perf_counter()
    result = call()
    t1 = time.perf_counter()
    stop.set()
    t.join()
    d = t1 - t0
    inside = [s for s in stamps if t0 + 0.1 * d < s < t1 - 0.1 * d]
    return len(inside), d, result


@pytest.mark.parametrize("name,call", [
    ("simulate", lambda: ngs.simulate(speed=30, duration=500, output_interval=0.01)),
    ("study", lambda: ngs.study(vary="sigma=0.2:0.4", samples=40, tyre="von-schlippe", threads=1)),
])
def test_computations_release_the_gil(name, call):
    old = sys.getswitchinterval()
    sys.setswitchinterval(0.001)
    try:
        inside, seconds, _ = progress_inside(call)
    finally:
        sys.setswitchinterval(old)
    assert inside > 0, f"{name} ({seconds:.3f} s) held the GIL: no Python thread ran meanwhile"


def test_two_threads_simulate_concurrently_and_get_the_serial_results():
    kwargs = [dict(speed=30, duration=50), dict(speed=25, duration=50, tyre="von-schlippe")]
    serial = [ngs.simulate(**k) for k in kwargs]
    results = [None, None]

    def work(i):
        results[i] = ngs.simulate(**kwargs[i])

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for got, want in zip(results, serial):
        for name in want:
            assert_same_doubles(got[name], want[name], f"threaded {name}")


# --- the wheel installs on enterprise Linux ---------------------------------------------------

def test_the_installed_wheel_needs_at_most_glibc_2_17_and_says_so():
    """The extension module's newest glibc symbol version, read by binutils' objdump, is at
    most 2.17 (RHEL/CentOS 7), and the wheel's tag says manylinux 2.17, so that pip on an
    older worker takes it instead of asking for a Rust toolchain."""
    import importlib.metadata
    import re
    import shutil

    from nose_gear_shimmy import _native
    if shutil.which("objdump") is None:
        pytest.fail("objdump not found (Debian's binutils)")
    symbols = subprocess.run(["objdump", "-T", _native.__file__], check=True, capture_output=True, text=True).stdout
    versions = {tuple(int(x) for x in v.split(".")) for v in re.findall(r"GLIBC_([0-9.]+)\b", symbols)}
    assert versions and max(versions) <= (2, 17), f"{_native.__file__} needs glibc {max(versions)}"
    wheel = importlib.metadata.distribution("nose-gear-shimmy").read_text("WHEEL") or ""
    tags = [line.split(":", 1)[1].strip() for line in wheel.splitlines() if line.startswith("Tag:")]
    assert tags and all(re.fullmatch(r"cp39-abi3-manylinux_2_17_x86_64|cp39-abi3-manylinux2014_x86_64", t)
                        for t in tags), tags


# --- a study's margin and sensitivity ---------------------------------------------------------

# A speed range that cuts through the onsets: cases stable throughout it, cases already
# unstable at its low end, and cases with an onset in it.
MARGIN_CLI = ["study", "--vary", "sigma=0.15:0.45", "--vary", "cvs=6e5:1.6e6", "--vary", "c=0:40",
              "--samples", "300", "--seed", "3", "--from", "17", "--to", "20"]
MARGIN_STUDY = dict(vary={"sigma": (0.15, 0.45), "cvs": (6e5, 1.6e6), "c": (0, 40)}, samples=300,
                    seed=3, speed_from=17, speed_to=20)


def test_margin_and_sensitivity_are_what_the_cli_prints(shimmy, tmp_path):
    import re
    r = run_cli(shimmy, *MARGIN_CLI, "--limit", "18.5", "--out", str(tmp_path / "s.csv"))
    m = re.search(r"onset below 18\.5 m/s: (\d+) of (\d+) cases, fraction ([0-9.]+), "
                  r"95 % Wilson interval \[([0-9.]+), ([0-9.]+)\]", r.stderr)
    s = re.search(r"sensitivity \(SRRC of onset on the varied parameters, (\d+) cases, "
                  r"R² = ([0-9.]+)\): (.*)", r.stderr)
    assert m and s, r.stderr
    results = ngs.study(**MARGIN_STUDY)
    assert {"ok", "no_onset", "unstable"} <= set(results["status"])
    for table in (results, ngs.study(**MARGIN_STUDY, output="csv"), ngs.study(**MARGIN_STUDY, output="frame")):
        margin = ngs.margin(table, 18.5)
        assert (margin["below"], margin["cases"]) == (int(m[1]), int(m[2]))
        assert [f"{margin['fraction']:.4f}", *(f"{x:.4f}" for x in margin["wilson_95"])] == [m[3], m[4], m[5]]
        ranking = ngs.sensitivity(table)
        assert ranking["cases"] == int(s[1]) and f"{ranking['r2']:.4f}" == s[2]
        assert ", ".join(f"{k} {v:+.4f}" for k, v in ranking["srrc"].items()) == s[3].strip()


def test_the_margin_of_a_study_run_in_chunks_is_the_margin_of_the_whole():
    # As nose_gear_shimmy.distributed assembles a study: chunks of consecutive cases, each
    # run with its first case's number, their columns joined in case order.
    cases = ngs.design_cases(vary=MARGIN_STUDY["vary"], samples=300, seed=3)
    whole = ngs.study(cases, speed_from=17, speed_to=20)
    halves = []
    for lo, hi in ((0, 130), (130, 300)):
        part = [{name: values[i] for name, values in cases.items()} for i in range(lo, hi)]
        halves.append(ngs.study(part, speed_from=17, speed_to=20, first_case=lo + 1))
    joined = {name: (halves[0][name] + halves[1][name] if isinstance(halves[0][name], list)
                     else np.concatenate([halves[0][name], halves[1][name]])) for name in whole}
    assert ngs.margin(joined, 18.5) == ngs.margin(whole, 18.5)
    assert ngs.sensitivity(joined) == ngs.sensitivity(whole)


def test_margin_and_sensitivity_refuse_what_is_not_a_study_table():
    with pytest.raises(ValueError, match="not a table of study"):
        ngs.margin({"time": np.zeros(3)}, 20)
    with pytest.raises(ValueError, match="no parameter is varied"):
        ngs.sensitivity(ngs.study([{"sigma": 0.3}, {"sigma": 0.3}, {"sigma": 0.3}]))
    with pytest.raises(ValueError, match="limit must be a finite number"):
        ngs.margin(ngs.study(**MARGIN_STUDY), float("nan"))
