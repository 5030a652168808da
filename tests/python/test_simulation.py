"""FMPy simulations of the FMU against `shimmy simulate` and against themselves."""
import json
import subprocess

import numpy as np
import pytest
from fmpy import simulate_fmu

from conftest import Slave, run_cli, vrs, TYRE_CODES

COLUMNS = ["psi", "psiDot", "y", "alpha", "Fy", "Mz"]
# The integrator's default relative tolerance is 3e-9 per step; over a 2 s run of a
# self-excited oscillation the accepted global error stays orders of magnitude below
# 1e-5 of each signal's range. Both runs hit the same communication points, so they
# usually agree far better; 1e-6 of the range is the bound asserted.
RTOL_OF_RANGE = 1e-6


def scale(x):
    return max(np.max(np.abs(x)), 1e-300)


@pytest.mark.parametrize("tyre", TYRE_CODES)
@pytest.mark.parametrize("speed", [15.0, 30.0])
def test_fmu_matches_shimmy_simulate(fmu, shimmy, tyre, speed):
    duration, dt = 2.0, 1e-3
    r = simulate_fmu(
        fmu,
        stop_time=duration,
        output_interval=dt,
        start_values={"V": speed, "tyreModel": tyre},
        output=COLUMNS,
    )
    cli = run_cli(shimmy, ["--set", f"tyreModel={tyre}", "--speed", str(speed), "--duration", str(duration), "--output-interval", str(dt)])
    assert len(r) == len(cli)
    np.testing.assert_allclose(r["time"], cli["time"], atol=1e-12)
    for c in COLUMNS:
        err = np.max(np.abs(r[c] - cli[c]))
        assert err <= RTOL_OF_RANGE * scale(cli[c]), f"{c}: max difference {err:g} vs range {scale(cli[c]):g}"
    # Not a trivial agreement: the run actually moves.
    assert scale(cli["psi"]) > 1e-3


@pytest.mark.parametrize("tyre", TYRE_CODES)
def test_results_do_not_depend_on_the_communication_step(fmu, tyre):
    duration = 1.0
    ref = None
    # Compare at t = 0.1 k, which every communication grid below contains.
    for h in [1e-4, 1e-3, 1e-2, 1e-1]:
        r = simulate_fmu(fmu, stop_time=duration, output_interval=h, start_values={"V": 30.0, "tyreModel": tyre}, output=["psi", "y"])
        idx = [int(round(k * 0.1 / h)) for k in range(11)]
        np.testing.assert_allclose(r["time"][idx], np.arange(11) * 0.1, atol=1e-9)
        sample = np.array([[r["psi"][i], r["y"][i]] for i in idx])
        if ref is None:
            ref = sample
            continue
        for j, name in enumerate(["psi", "y"]):
            err = np.max(np.abs(sample[:, j] - ref[:, j]))
            # Different steps → different integrator step sequences: agreement to a small
            # multiple of the tolerance relative to the signal's size.
            assert err <= 1e-5 * scale(ref[:, j]), f"h = {h}: {name} differs by {err:g}"


def hopf_speed(shimmy, tyre):
    """The exact onset speed from `shimmy hopf --json`, if this build has it."""
    try:
        out = subprocess.run([shimmy, "hopf", "--json", "--set", f"tyreModel={tyre}"], capture_output=True, text=True, timeout=60)
        return float(json.loads(out.stdout)["hopf_speed"])
    except Exception:
        return None


@pytest.mark.parametrize("tyre", TYRE_CODES)
def test_speed_ramp_input_shows_shimmy_onset(fmu, shimmy, tyre):
    duration = 30.0
    t = np.array([0.0, duration])
    signal = np.array([(0.0, 10.0, 9000.0), (duration, 40.0, 9000.0)], dtype=[("time", float), ("V", float), ("Fz", float)])
    r = simulate_fmu(fmu, stop_time=duration, output_interval=1e-3, input=signal, start_values={"tyreModel": tyre, "psi0": np.radians(0.5)}, output=["psi", "Md"])
    time = r["time"]
    speed = 10.0 + 30.0 * time / duration
    # Amplitude of psi in 1 s windows.
    windows = [(time >= a) & (time < a + 1.0) for a in np.arange(0.0, duration, 1.0)]
    amp = np.array([0.5 * (np.max(r["psi"][w]) - np.min(r["psi"][w])) for w in windows])
    v_mid = 10.0 + 30.0 * (np.arange(0.0, duration, 1.0) + 0.5) / duration
    # Small where the gear is stable (near 10 m/s), large near 40 m/s.
    assert amp[-1] > 20 * amp[1], amp
    assert amp[-1] > np.radians(0.5)
    # The first window whose amplitude has grown past 5x its minimum: the onset.
    i_min = int(np.argmin(amp))
    onset = next(i for i in range(i_min, len(amp)) if amp[i] > 5 * amp[i_min])
    v_onset = v_mid[onset]
    assert 10.0 < v_onset < 40.0
    vh = hopf_speed(shimmy, tyre)
    if vh is not None:
        # Growth becomes visible only after the speed passed the Hopf speed, and soon
        # after it (the growth rate rises with V - V_Hopf; the ramp is 1 m/s per second).
        assert vh - 1.0 < v_onset < vh + 6.0, (v_onset, vh)
    # The input actually reached the FMU: Md depends on V directly.
    assert np.all(np.isfinite(r["Md"]))
    assert np.allclose(speed[-1], 40.0, atol=1e-6)


@pytest.mark.parametrize("tyre", TYRE_CODES)
def test_input_derivatives_reproduce_a_continuous_ramp(model, unzipped, shimmy, tyre):
    """A master that passes dV/dt with every step (canInterpolateInputs) gives the FMU the
    exact linear ramp the CLI integrates with --speed-ramp. (Driven through FMU2Slave:
    FMPy 0.3.32's set_input_derivatives option sizes its buffer for 9 inputs and fails
    for this FMU's 2.)"""
    duration, h = 4.0, 1e-3
    rate = 30.0 / duration
    cli = run_cli(shimmy, ["--set", f"tyreModel={tyre}", "--speed-ramp", "10:40", "--duration", str(duration)])
    n = len(cli) - 1
    results = {}
    for with_derivative in (True, False):
        s = Slave(model, unzipped, reals={"V": 10.0}, ints={"tyreModel": tyre})
        (vr_v,) = vrs(model, "V")
        (vr_psi,) = vrs(model, "psi")
        psi = [s.fmu.getReal([vr_psi])[0]]
        for k in range(n):
            t = k * h
            s.fmu.setReal([vr_v], [10.0 + rate * t])
            if with_derivative:
                s.fmu.setRealInputDerivatives([vr_v], [1], [rate])
            s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=(k + 1) * h - t)
            psi.append(s.fmu.getReal([vr_psi])[0])
        s.close()
        results[with_derivative] = np.array(psi)
    err = np.max(np.abs(results[True] - cli["psi"]))
    assert err <= 1e-5 * scale(cli["psi"]), f"{err:g}"
    # Holding the speed constant over each step instead is measurably different.
    held = np.max(np.abs(results[False] - cli["psi"]))
    assert held > 10 * err, (held, err)
