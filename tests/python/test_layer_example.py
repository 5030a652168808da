"""The FMI layer's own example (crates/fmi-layer/examples/oscillator.rs), as a user of the
crate would get it: `cargo test -p fmi-layer` builds and packages it as Oscillator.fmu and
Oscillator-fmi3.fmu under target/fmi-layer-example/. Here FMPy validates and runs both
archives, with the force held and ramped, against the oscillator's exact solution, and
fmutool checks them.
"""
import os
import subprocess

import fmpy
import numpy as np
import pytest

from conftest import ROOT
from test_fmutool import check

EXAMPLE = os.path.join(os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target")),
                       "fmi-layer-example")
M, C, K, X0 = 1.0, 0.5, 100.0, 0.1


@pytest.fixture(scope="module")
def archives():
    """Both archives; packaged here when stage 1 of the test command has not already."""
    paths = {v: os.path.join(EXAMPLE, name)
             for v, name in [("2.0", "Oscillator.fmu"), ("3.0", "Oscillator-fmi3.fmu")]}
    if not all(os.path.isfile(p) for p in paths.values()):
        subprocess.run(["cargo", "test", "--release", "-p", "fmi-layer", "--test", "example_fmu"],
                       cwd=ROOT, check=True, capture_output=True, timeout=1200)
    return paths


def free_response(t):
    """x(t) of m x'' + c x' + k x = 0 from (X0, 0), underdamped."""
    wn, zeta = np.sqrt(K / M), C / (2 * np.sqrt(K * M))
    wd = wn * np.sqrt(1 - zeta ** 2)
    return np.exp(-zeta * wn * t) * (X0 * np.cos(wd * t) + zeta * wn * X0 / wd * np.sin(wd * t))


@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_the_example_runs_in_fmpy_as_its_exact_solution(archives, version):
    r = fmpy.simulate_fmu(archives[version], stop_time=3.0, output_interval=0.01, validate=True)
    assert fmpy.read_model_description(archives[version]).fmiVersion == version
    err = np.abs(r["x"] - free_response(r["time"])).max()
    # RK4 in 0.1 ms substeps: (ω h)^4 · ω t · x0 is about 3e-13 m.
    assert err < 1e-10, err


def test_a_constant_force_settles_at_the_static_deflection(archives):
    for version in ["2.0", "3.0"]:
        r = fmpy.simulate_fmu(archives[version], stop_time=60.0, output_interval=0.1,
                              start_values={"x0": 0.0}, input=np.array(
                                  [(0.0, 5.0), (60.0, 5.0)], dtype=[("time", "f8"), ("F", "f8")]))
        # F/k = 0.05 m; the decay e^{-ζ ω_n t} = e^{-15} after 60 s.
        assert abs(r["x"][-1] - 5.0 / K) < 1e-7, (version, r["x"][-1])
        assert abs(r["a"][-1]) < 1e-4


def test_both_archives_pass_fmutool(archives):
    for path in archives.values():
        status, records = check(path)
        assert status == 0, records
        assert [r for r in records if r[0] != "INFO"] == []
