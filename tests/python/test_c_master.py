"""A C master built now with the system compiler against FMPy's official FMI 2.0 headers."""
import subprocess

import numpy as np
import pytest
from fmpy import simulate_fmu

from conftest import build_c_master, parse_master, TYRE_CODES


@pytest.fixture(scope="module")
def master(tmp_path_factory):
    return build_c_master(tmp_path_factory.mktemp("cmaster"), "cc")


@pytest.mark.parametrize("tyre_model", TYRE_CODES)
def test_c_master_runs_the_fmu_through_the_official_typedefs(master, so_path, model, fmu, tyre_model):
    speed, duration, step = 30.0, 1.0, 1e-3
    out = subprocess.run([master, so_path, model.guid, str(tyre_model), str(speed), str(duration), str(step)],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    run = parse_master(out.stdout)
    assert run["symbols"] == 34
    assert run["replayed"] == 500
    # Every bad input: fmi2Error (3) and a logged message.
    assert set(run["refused"]) == {"unknown-value-reference", "null-value-array", "null-reference-array",
                                   "nan-speed", "corrupted-state"}
    for what, (status, logged) in run["refused"].items():
        assert status == 3 and logged >= 1, what
    # fmi2SetDebugLogging(fmi2True, {"logStatusError"}): nothing else was logged.
    assert run["other_messages"] == 0
    # Same trajectory, to the last bit, as FMPy driving the same FMU.
    r = simulate_fmu(fmu, stop_time=duration, output_interval=step,
                     start_values={"V": speed, "tyreModel": tyre_model}, output=["psi"])
    assert np.array_equal(run["psi"], r["psi"][1:])
    # 30 m/s is past the onset of both tyre models: a developed oscillation of degrees.
    assert run["amplitude"] > np.radians(1.0)


def test_the_importers_tolerance_is_the_integrators_in_the_c_master_and_fmpy(master, so_path, model, fmu):
    # 50 ms steps: long enough for the integrator's steps, so the result, to depend on it.
    speed, duration, step, tolerance = 30.0, 1.0, 0.05, 1e-6
    out = subprocess.run([master, so_path, model.guid, "1", str(speed), str(duration), str(step), str(tolerance)],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    run = parse_master(out.stdout)
    given = simulate_fmu(fmu, stop_time=duration, output_interval=step, relative_tolerance=tolerance,
                         start_values={"V": speed}, output=["psi"])
    assert np.array_equal(run["psi"], given["psi"][1:])
    # The same as setting the parameter, and not what the default tolerance gives.
    as_parameter = simulate_fmu(fmu, stop_time=duration, output_interval=step,
                                start_values={"V": speed, "tolerance": tolerance}, output=["psi"])
    default = simulate_fmu(fmu, stop_time=duration, output_interval=step, start_values={"V": speed}, output=["psi"])
    assert np.array_equal(given["psi"], as_parameter["psi"])
    assert not np.array_equal(given["psi"], default["psi"])
    # A parameter set explicitly wins over the importer's tolerance.
    both = simulate_fmu(fmu, stop_time=duration, output_interval=step, relative_tolerance=tolerance,
                        start_values={"V": speed, "tolerance": 1e-10}, output=["psi"])
    tight = simulate_fmu(fmu, stop_time=duration, output_interval=step,
                         start_values={"V": speed, "tolerance": 1e-10}, output=["psi"])
    assert np.array_equal(both["psi"], tight["psi"])
    assert not np.array_equal(both["psi"], given["psi"])
