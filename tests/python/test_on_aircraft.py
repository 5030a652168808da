"""The taxi run as one system (gear and aircraft integrated together, the monolithic
reference of the taxi co-simulation): `shimmy simulate --on-aircraft` and the Python
package's `simulate(on_aircraft=True)` give the same numbers to the last bit, follow
the prescribed speed schedule exactly, and refuse what the aircraft provides itself."""
import io
import subprocess

import numpy as np
import pytest

nose_gear_shimmy = pytest.importorskip("nose_gear_shimmy")

PSI0 = float(np.radians(0.5))
ARGS = ["simulate", "--on-aircraft", "--speed-ramp", "15:21", "--duration", "6",
        "--output-interval", "0.001", "--set", f"psi0={PSI0!r}"]


def cli_columns(shimmy, args):
    out = subprocess.run([shimmy, *args], capture_output=True, text=True, check=True).stdout
    names = out.splitlines()[0].split(",")
    data = np.loadtxt(io.StringIO(out), delimiter=",", skiprows=1)
    return {name: data[:, i] for i, name in enumerate(names)}


def test_the_cli_and_the_package_give_the_same_run_to_the_last_bit(shimmy):
    cli = cli_columns(shimmy, ARGS)
    py = nose_gear_shimmy.simulate(on_aircraft=True, speed_ramp=(15.0, 21.0), duration=6.0,
                                   output_interval=0.001, set={"psi0": PSI0})
    assert list(py) == list(cli)
    for name in cli:
        assert py[name].tobytes() == cli[name].tobytes(), name


def test_the_speed_and_the_distance_follow_the_schedule(shimmy):
    """V = 15 + t and, the heading staying below a milliradian, the distance along the
    runway 15 t + t²/2 (cos of the heading differs from 1 by less than 1e-6)."""
    c = cli_columns(shimmy, ARGS)
    t = c["time"]
    assert len(t) == 6001 and t[-1] == 6.0
    # (rounding accumulated over 6000 output steps)
    assert np.max(np.abs(c["V"] - (15.0 + t))) < 1e-10
    assert np.max(np.abs(c["heading"])) < 1e-3
    assert np.max(np.abs(c["x"] - (15.0 * t + 0.5 * t * t))) < 1e-6 * 54.0
    # The structure's moment on the airframe at t = 0, by the default stiffness
    # (the airframe moment c psi' + k(psi) - T_s with psi' = 0 and no steering):
    # k(psi) = b0 + b1 psi + b2 psi^2 + b3 psi^3.
    p = nose_gear_shimmy.parameters()
    b = [p[f"b{i}"][0] for i in range(4)]
    k = sum(bi * PSI0 ** i for i, bi in enumerate(b))
    assert c["MzAirframe"][0] == pytest.approx(k, rel=1e-12)


def test_below_the_onset_it_decays_and_above_it_grows(shimmy):
    """The ramp crosses the onset on the aircraft (hopf --on-aircraft, about 18.58 m/s)
    at t = 3.6 s: the oscillation shrinks before and grows after."""
    c = cli_columns(shimmy, ARGS)
    t, psi = c["time"], c["psi"]
    spread = lambda a, b: np.ptp(psi[(t >= a) & (t < b)])
    assert spread(2.5, 3.0) < spread(0.5, 1.0)
    assert spread(5.5, 6.0) > spread(4.0, 4.5)
    # The airframe takes part: its yaw rate oscillates at the shimmy frequency on the
    # aircraft (hopf --on-aircraft: 47.09 Hz), counted by its zero crossings over 5..6 s.
    r = c["yawRate"]
    late = t >= 5.0
    crossings = np.count_nonzero(np.diff(np.sign(r[late])) != 0)
    assert abs(crossings / 2 - 47.09) <= 2, crossings


@pytest.mark.parametrize("extra, message", [
    (["--tyre", "von-schlippe"], "von Schlippe"),
    (["--input", "yawRate=0.1"], "yawRate is the aircraft's"),
    (["--input", "steeringAngle=0:0.1"], "constant steering command"),
    (["--aircraft", "wingspan=3"], "unknown aircraft parameter"),
    (["--aircraft", "mainGearPosition=1"], "behind the CG"),
])
def test_what_the_aircraft_provides_or_cannot_take_is_refused_by_name(shimmy, extra, message):
    out = subprocess.run([shimmy, *ARGS, *extra], capture_output=True, text=True)
    assert out.returncode == 2, out
    assert message in out.stderr, out.stderr


def test_the_package_refuses_alike():
    with pytest.raises(ValueError, match="finite speed >= 0"):
        nose_gear_shimmy.simulate(on_aircraft=True, speed_ramp=(5.0, -5.0), duration=2.0)
    # What the command line accepts, the package does too: 0 for an aircraft's input,
    # a steering command given as a constant ramp.
    a = nose_gear_shimmy.simulate(on_aircraft=True, speed=20.0, duration=0.1,
                                  inputs={"yawRate": 0.0, "steeringAngle": (0.05, 0.05)})
    b = nose_gear_shimmy.simulate(on_aircraft=True, speed=20.0, duration=0.1,
                                  inputs={"steeringAngle": 0.05})
    assert a["psi"].tobytes() == b["psi"].tobytes()
    with pytest.raises(ValueError, match="constant steeringAngle"):
        nose_gear_shimmy.simulate(on_aircraft=True, speed=20.0, inputs={"vLat": 0.1})
    with pytest.raises(ValueError, match="nose-wheel load"):
        nose_gear_shimmy.simulate(on_aircraft=True, speed=20.0, load=5000.0)
    with pytest.raises(ValueError, match="unknown aircraft parameter"):
        nose_gear_shimmy.simulate(on_aircraft=True, speed=20.0, aircraft={"wingspan": 3.0})
    with pytest.raises(ValueError, match="needs on_aircraft"):
        nose_gear_shimmy.simulate(speed=20.0, aircraft={"mass": 5000.0})
