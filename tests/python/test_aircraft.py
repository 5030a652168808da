"""The example aircraft FMU (crates/aircraft-fmu, the FMI layer's third model): valid,
running alone in FMPy in both standards, and coupled to the nose gear FMU through the
connections its `airframe` terminal names. The archives are fmu/build.sh's (stage 2 of
the test command), with the binaries that ship."""
import os
import subprocess

import fmpy
import fmpy.validation
import numpy as np
import pytest

from test_fmutool import check

@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_the_aircraft_fmu_validates_and_passes_fmutool(aircraft, version):
    assert fmpy.validation.validate_fmu(aircraft[version]) == []
    status, records = check(aircraft[version])
    assert status == 0, records
    assert [r for r in records if r[0] != "INFO"] == []


def test_a_side_slip_decays_alike_in_both_standards(aircraft):
    runs = [fmpy.simulate_fmu(aircraft[v], stop_time=10.0, output_interval=0.01,
                              start_values={"taxiSpeed0": 20.0, "lateralVelocity0": 0.5},
                              output=["lateralVelocity", "yawRate", "Fz", "V"])
            for v in ("2.0", "3.0")]
    two, three = runs
    for name in ("lateralVelocity", "yawRate"):
        assert two[name].tobytes() == three[name].tobytes(), name
    # The main tyres behind the CG weathercock the aircraft into its path.
    assert abs(two["lateralVelocity"][-1]) < 1e-3 * 0.5
    # The static nose-wheel load: 6000 kg g 0.765 m / 5 m.
    assert two["Fz"][0] == pytest.approx(6000 * 9.80665 * 0.765 / 5.0, rel=1e-12)
    assert np.all(two["V"] == 20.0)


def slave(path, name):
    md = fmpy.read_model_description(path)
    from fmpy.fmi2 import FMU2Slave
    s = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(path),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    return s, {v.name: v.valueReference for v in md.modelVariables}


def test_steering_left_turns_the_aircraft_left_through_the_gear(aircraft, fmu):
    """The two FMUs coupled as the terminals say (aircraft V, vLat, yawRate, Fz,
    steeringAngle to the gear; the gear's FyAirframe, MzAirframe back), 1 ms steps: a
    steering command to the left (positive) makes the gear's tyre pull the nose left, and
    the aircraft yaws and drifts left."""
    plane, pv = slave(aircraft["2.0"], "aircraft")
    gear, gv = slave(fmu, "gear")
    for s in (plane, gear):
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
    plane.setReal([pv["taxiSpeed0"], pv["steeringCommand"]], [5.0, 0.05])
    gear.setReal([gv["psi0"]], [0.0])
    for s in (plane, gear):
        s.exitInitializationMode()
    to_gear = ["V", "vLat", "yawRate", "Fz", "steeringAngle"]
    to_plane = ["FyAirframe", "MzAirframe"]
    h = 1e-3
    for k in range(5000):
        gear.setReal([gv[n] for n in to_gear], plane.getReal([pv[n] for n in to_gear]))
        plane.setReal([pv[n] for n in to_plane], gear.getReal([gv[n] for n in to_plane]))
        gear.doStep(k * h, h)
        plane.doStep(k * h, h)
    r, y, heading = plane.getReal([pv["yawRate"], pv["y"], pv["heading"]])
    psi = gear.getReal([gv["psi"]])[0]
    for s in (plane, gear):
        s.terminate()
        s.freeInstance()
    assert r > 0 and heading > 0 and y > 0, (r, heading, y)
    # The nose wheel follows the collar (within the tyre's twist of the structure).
    assert 0 < psi < 0.06
    # A steady turn of a wheel at 0.05 rad on a 5 m wheelbase: r is at most u delta / L.
    assert r < 5.0 * 0.05 / 5.0 * 1.05


def coupled_amplitudes(aircraft_fmu, gear_fmu, speed, seconds=4.0, h=1e-3):
    """The gear and the aircraft co-simulated at `speed` from a small yaw (0.2 deg):
    the gear's half peak-to-peak psi over the first and the last half second."""
    plane, pv = slave(aircraft_fmu, "aircraft")
    gear, gv = slave(gear_fmu, "gear")
    for s in (plane, gear):
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
    plane.setReal([pv["taxiSpeed0"]], [speed])
    gear.setReal([gv["psi0"]], [np.radians(0.2)])
    for s in (plane, gear):
        s.exitInitializationMode()
    to_gear = ["V", "vLat", "yawRate", "Fz", "steeringAngle"]
    to_plane = ["FyAirframe", "MzAirframe"]
    n = int(round(seconds / h))
    psi = np.empty(n)
    for k in range(n):
        gear.setReal([gv[x] for x in to_gear], plane.getReal([pv[x] for x in to_gear]))
        plane.setReal([pv[x] for x in to_plane], gear.getReal([gv[x] for x in to_plane]))
        gear.doStep(k * h, h)
        plane.doStep(k * h, h)
        psi[k] = gear.getReal([gv["psi"]])[0]
    for s in (plane, gear):
        s.terminate()
        s.freeInstance()
    half = int(0.5 / h)
    spread = lambda x: (x.max() - x.min()) / 2
    return spread(psi[:half]), spread(psi[-half:])


def test_the_onset_on_the_aircraft_separates_decay_from_growth_in_co_simulation(aircraft, fmu, shimmy):
    """`shimmy hopf --on-aircraft` against the co-simulated pair: 3 % below its onset
    speed a small yaw oscillation dies out, 3 % above it grows."""
    import json
    out = subprocess.run([shimmy, "hopf", "--on-aircraft", "--json"], capture_output=True,
                         text=True, check=True)
    onset = json.loads(out.stdout)["on_aircraft"]["hopf_speed"]
    assert 15.0 < onset < 25.0, onset
    first, last = coupled_amplitudes(aircraft["2.0"], fmu, 0.97 * onset)
    assert last < 0.5 * first, (onset, first, last)
    first, last = coupled_amplitudes(aircraft["2.0"], fmu, 1.03 * onset)
    assert last > 2.0 * first, (onset, first, last)


def test_between_the_two_onsets_the_gear_shimmies_on_the_aircraft_only(aircraft, fmu, shimmy):
    """Halfway between the onset on the aircraft and the higher one on a rigid mount (at the
    same nose-wheel load), the co-simulated gear on the aircraft shimmies and the gear on a
    rigid mount does not: the airframe's motion lowers the onset, as the coupled
    linearisation says."""
    import json
    out = json.loads(subprocess.run([shimmy, "hopf", "--on-aircraft", "--json"],
                                    capture_output=True, text=True, check=True).stdout)
    on_aircraft, rigid = out["on_aircraft"]["hopf_speed"], out["rigid_mount"]["hopf_speed"]
    assert on_aircraft < rigid
    middle = 0.5 * (on_aircraft + rigid)
    first, last = coupled_amplitudes(aircraft["2.0"], fmu, middle, seconds=8.0)
    assert last > 1.1 * first, (middle, first, last)
    r = fmpy.simulate_fmu(fmu, stop_time=8.0, output_interval=1e-3, output=["psi"],
                          start_values={"V": middle, "Fz": out["nose_load"], "psi0": np.radians(0.2)})
    half = 500
    spread = lambda x: (x.max() - x.min()) / 2
    assert spread(r["psi"][-half:]) < 0.9 * spread(r["psi"][:half])
