"""The gear on a moving airframe through FMPy, in both archives: the coupling inputs
(vLat, yawRate, steeringAngle, steeringTorque) and the loads on the airframe (FxAirframe,
FyAirframe, MzAirframe), against values worked out by hand from the equations in
docs/model.md ("The gear on a moving airframe")."""
import math
import xml.etree.ElementTree as ET
import zipfile

import fmpy
import fmpy.validation
import numpy as np
import pytest

from conftest import fmu3_path

V, FZ = 30.0, 9000.0
# Defaults of the gear (crates/core/src/params.rs): e, a, sigma, cFalpha, kappa.
E, A, SIGMA, C_F_ALPHA, KAPPA = 0.1, 0.1, 0.3, 20.0, 0.15
# A structure far stiffer than the tyre holds the gear at psi = steeringAngle.
HELD = {"b1": 1e12, "b2": 0.0, "b3": 0.0, "c": 1e7, "tolerance": 1e-10}
COUPLING = ["vLat", "yawRate", "steeringAngle", "steeringTorque"]
AIRFRAME = ["FxAirframe", "FyAirframe", "MzAirframe"]


@pytest.fixture(params=["2.0", "3.0"])
def archive(request, fmu):
    return fmu if request.param == "2.0" else fmu3_path()


def run(archive, start, stop=0.5, outputs=("psi", "y", "Fy", "Mz", *AIRFRAME)):
    return fmpy.simulate_fmu(archive, stop_time=stop, output_interval=1e-2,
                             start_values=start, output=list(outputs))


def test_the_coupling_inputs_and_airframe_loads_are_declared(archive):
    md = fmpy.read_model_description(archive)
    by_name = {v.name: v for v in md.modelVariables}
    units = {"vLat": "m/s", "yawRate": "rad/s", "steeringAngle": "rad",
             "steeringTorque": "N.m", "FxAirframe": "N", "FyAirframe": "N",
             "MzAirframe": "N.m"}
    for name, unit in units.items():
        v = by_name[name]
        assert v.causality == ("input" if name in COUPLING else "output"), name
        assert v.unit == unit, name
    for name in COUPLING:
        assert float(by_name[name].start) == 0.0
    # MzAirframe = c (psiDot - der(steeringAngle)) + k(psi - steeringAngle) - steeringTorque
    # depends directly on the steering angle and torque, and on the yaw rate through
    # psiDot, which jumps with a jump of the yaw rate or the steering angle (the wheel
    # keeps its momentum: I_z (dpsiDot + dr) = c ddelta); on no other input.
    direct = {}
    for u in md.outputs:
        direct[u.variable.name] = sorted(d.name for d in (u.dependencies or []))
    assert direct["MzAirframe"] == ["steeringAngle", "steeringTorque", "yawRate"]
    assert direct["psiDot"] == ["steeringAngle", "yawRate"]
    assert direct["FxAirframe"] == direct["FyAirframe"] == direct["Fy"] == ["Fz"]


def test_a_yaw_rate_set_between_steps_moves_psi_dot_at_once(fmu):
    """Through FMPy, as a master that gives no derivatives would: yawRate set from 0 to
    0.2 rad/s and steeringAngle to 0.05 rad between two steps changes psiDot at once by
    -0.2 + c 0.05 / I_z (defaults c = 10 N m s/rad, I_z = 1 kg m^2: +0.3), psi not at
    all; setting the same values again changes nothing."""
    from fmpy.fmi2 import FMU2Slave
    md = fmpy.read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(fmu),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="jump")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([vr["V"], vr["psi0"]], [20.0, 0.01])
    s.exitInitializationMode()
    for k in range(7):
        s.doStep(k * 1e-3, 1e-3)
    psi, psi_dot = s.getReal([vr["psi"], vr["psiDot"]])
    s.setReal([vr["yawRate"], vr["steeringAngle"]], [0.2, 0.05])
    after = s.getReal([vr["psi"], vr["psiDot"]])
    assert after[0] == psi
    assert after[1] == pytest.approx(psi_dot - 0.2 + 10.0 * 0.05 / 1.0, abs=1e-15)
    s.setReal([vr["yawRate"], vr["steeringAngle"]], [0.2, 0.05])
    assert s.getReal([vr["psi"], vr["psiDot"]]) == after
    s.terminate()
    s.freeInstance()


def test_both_archives_give_the_coupling_the_same_value_references(fmu):
    # Both archives list the same coupling variables with the same value references.
    refs = []
    for path in (fmu, fmu3_path()):
        with zipfile.ZipFile(path) as z:
            root = ET.fromstring(z.read("modelDescription.xml"))
        refs.append({e.get("name"): e.get("valueReference") for e in root.iter()
                     if e.get("name") in COUPLING + AIRFRAME})
    assert refs[0] == refs[1] and len(refs[0]) == 7


def test_zero_coupling_is_the_uncoupled_gear_to_the_bit(archive):
    plain = run(archive, {"V": V})
    zero = run(archive, {"V": V, **{name: 0.0 for name in COUPLING}})
    for name in ("psi", "y", "Fy", "Mz"):
        assert plain[name].tobytes() == zero[name].tobytes(), name


def test_side_slip_gives_the_loads_of_a_wheel_yawed_by_minus_v_over_speed(archive):
    side_slip = 0.3
    yaw = -side_slip / V
    slipping = run(archive, {"V": V, "psi0": 0.0, "vLat": side_slip, **HELD})
    steered = run(archive, {"V": V, "psi0": yaw, "steeringAngle": yaw, **HELD})
    # Somieski's linear range: Fy = cFalpha Fz alpha with alpha = -vLat/V: -1800 N.
    expected = C_F_ALPHA * FZ * yaw
    assert expected == pytest.approx(-1800.0)
    assert slipping["Fy"][-1] == pytest.approx(expected, rel=1e-6)
    assert slipping["Fy"][-1] == pytest.approx(steered["Fy"][-1], rel=1e-7)
    assert slipping["Mz"][-1] == pytest.approx(steered["Mz"][-1], rel=1e-7)
    # The side force turned through psi (about 1e-10 rad here) into airframe axes.
    psi = slipping["psi"][-1]
    assert slipping["FyAirframe"][-1] == pytest.approx(expected * math.cos(psi), rel=1e-6)
    assert abs(slipping["FxAirframe"][-1]) < 1e-6


def test_the_kinematic_turn_leaves_the_tyre_undeflected(archive):
    side_slip, yaw_rate = 0.4, 0.2
    psi = (side_slip - (E - A) * yaw_rate) / V
    torque = KAPPA / V * A * A * C_F_ALPHA * FZ * yaw_rate  # balances M_d of the turn
    r = run(archive, {"V": V, "psi0": psi, "psiDot0": 0.0, "y0": 0.0, "vLat": side_slip,
                      "yawRate": yaw_rate, "steeringAngle": psi, "steeringTorque": torque},
            stop=2.0)
    assert np.abs(r["y"]).max() < 1e-12
    assert np.abs(r["psi"] - psi).max() < 1e-12
    assert np.abs(r["Fy"]).max() < 1e-6
    # The structure is untwisted, so the airframe feels only the steering torque's reaction.
    assert r["MzAirframe"][-1] == pytest.approx(-torque, rel=1e-9)


# von Schlippe's string (crates/core/src/tyre/von_schlippe.rs): Fy = G_F (y1 + y2),
# Mz = G_M (y1 - y2), with the default foundation stiffness cvs.
CVS = 1.2411e6
G_F, G_M = CVS * (A + SIGMA), CVS * (A * A / 3.0 + SIGMA * (A + SIGMA))


@pytest.mark.parametrize("kinematics", [1, 2])
def test_von_schlippe_keeps_its_trace_on_the_ground_in_a_side_slip(archive, kinematics):
    """Held at psi = 0 on a swivel side-slipping at beta = vLat/V: y1 settles at
    -sigma beta and the trace drifts 2a beta across the frame before the rear point
    meets it, y2 = -(sigma + 2a) beta, whichever the sign convention."""
    side_slip = 0.3
    beta = side_slip / V
    r = run(archive, {"V": V, "tyreModel": 2, "vonSchlippeKinematics": kinematics,
                      "psi0": 0.0, "vLat": side_slip, **HELD}, stop=0.2)
    y1, y2 = -SIGMA * beta, -(SIGMA + 2 * A) * beta
    assert r["Fy"][-1] == pytest.approx(G_F * (y1 + y2), rel=1e-6)
    assert r["Mz"][-1] == pytest.approx(G_M * (y1 - y2), rel=1e-6)


@pytest.mark.parametrize("kinematics", [1, 2])
def test_von_schlippe_rolls_a_steady_turn_without_slip_undeflected(archive, kinematics):
    """The slip-free steady turn (MODEL.md's check): the gear held at the kinematic-turn
    yaw psi = (vLat - (e - a) yawRate)/V, where the front contact runs along the
    wheel's heading. With the consistent signs (2) the ground's drift under the contact,
    2a psi over the string's length, is what the wheel line turns the rear point by:
    y1 = y2 = 0, no load. With the published signs (1) y2 = -4a psi. The caster is 0.3 m
    so that the yaw rate's lever e - a is not 0."""
    side_slip, yaw_rate, caster = 0.4, 0.2, 0.3
    psi = (side_slip - (caster - A) * yaw_rate) / V
    assert psi == pytest.approx(0.012, abs=1e-15)
    torque = KAPPA / V * A * A * C_F_ALPHA * FZ * yaw_rate
    r = run(archive, {"V": V, "tyreModel": 2, "vonSchlippeKinematics": kinematics,
                      "e": caster, **HELD, "psi0": psi, "psiDot0": 0.0, "y0": 0.0,
                      "vLat": side_slip, "yawRate": yaw_rate, "steeringAngle": psi,
                      "steeringTorque": torque}, stop=0.2)
    late = r["time"] > 0.02  # after the first 2a of travel the rear reads the turn's trace
    y2 = 0.0 if kinematics == 2 else -4 * A * psi
    scale = G_F * 4 * A * psi
    assert np.abs(r["y"][late]).max() < 1e-9
    assert np.abs(r["Fy"][late] - G_F * y2).max() < 1e-6 * scale
    assert np.abs(r["Mz"][late] + G_M * y2).max() < 1e-6 * scale


def test_a_steering_ramp_is_followed_and_both_standards_agree_to_the_bit(fmu):
    results = []
    for path in (fmu, fmu3_path()):
        md = fmpy.read_model_description(path)
        vr = {v.name: v.valueReference for v in md.modelVariables}
        unzipped = fmpy.extract(path)
        if md.fmiVersion == "2.0":
            from fmpy.fmi2 import FMU2Slave as Slave
            s = Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ramp")
        else:
            from fmpy.fmi3 import FMU3Slave as Slave
            s = Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ramp")
        s.instantiate()
        if md.fmiVersion == "2.0":
            s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        set_real = s.setReal if md.fmiVersion == "2.0" else s.setFloat64
        get_real = s.getReal if md.fmiVersion == "2.0" else s.getFloat64
        # Below the onset speed and from rest, so that only the steering moves the gear.
        set_real([vr["V"], vr["psi0"]], [5.0, 0.0])
        s.exitInitializationMode()
        rows = []
        for k in range(200):
            t = k * 5e-3
            # 0.1 rad/s of steering, given as value and derivative at each point.
            delta = 0.1 * t
            if md.fmiVersion == "2.0":
                set_real([vr["steeringAngle"]], [delta])
                s.setRealInputDerivatives([vr["steeringAngle"]], [1], [0.1])
            else:
                set_real([vr["steeringAngle"], vr["der(steeringAngle)"]], [delta, 0.1])
            s.doStep(t, 5e-3)
            rows.append(get_real([vr["psi"], vr["MzAirframe"], vr["steeringAngle"]]))
        s.terminate()
        s.freeInstance()
        results.append(np.array(rows))
    two, three = results
    assert two.tobytes() == three.tobytes()
    # The input is advanced along its ramp to each communication point.
    assert two[-1, 2] == pytest.approx(0.1 * 1.0, rel=1e-12)
    # The gear follows the steering, held back by the tyre: after 1 s at 0.1 rad/s it
    # has turned, the same way, by less than the collar.
    assert 0.0 < two[-1, 0] < 0.1


def test_the_fmi3_archive_groups_the_attachment_as_one_terminal(fmu):
    """terminalsAndIcons/terminalsAndIcons.xml: valid against the FMI 3.0 schema FMPy
    ships, read by fmutool's terminal reader, and its members are the model's variables
    of the attachment; the archive still validates in FMPy."""
    import os
    from lxml import etree
    from fmu_manipulation_toolbox.terminals import Terminals
    path = fmu3_path()
    with zipfile.ZipFile(path) as z:
        text = z.read("terminalsAndIcons/terminalsAndIcons.xml")
    schema_dir = os.path.join(os.path.dirname(fmpy.__file__), "schema", "fmi3")
    schema = etree.XMLSchema(etree.parse(os.path.join(schema_dir, "fmi3TerminalsAndIcons.xsd")))
    document = etree.fromstring(text)
    assert schema.validate(document), schema.error_log
    unzipped = fmpy.extract(path)
    terminals = Terminals(unzipped)
    assert [t.name for t in terminals] == ["airframe"]
    airframe = terminals["airframe"]
    assert airframe.matching == "bus"
    assert list(airframe.members) == ["V", "Fz", *COUPLING, *AIRFRAME]
    assert all(member == variable for member, variable in airframe.members.items())
    causality = {v.name: v.causality for v in fmpy.read_model_description(path).modelVariables}
    assert [causality[m] for m in airframe.members] == ["input"] * 6 + ["output"] * 3
    assert fmpy.validation.validate_fmu(path) == []
    # The FMI 2.0 archive has no such file (FMI 2.0 has no terminals).
    with zipfile.ZipFile(fmu) as z:
        assert not any(n.startswith("terminalsAndIcons/") for n in z.namelist())


def test_both_archives_carry_the_figure_of_the_signs(fmu):
    """documentation/gear_from_above.svg: the page shows it, and it names every quantity
    whose sign an engineer wiring the gear to an airframe must get right."""
    for path in (fmu, fmu3_path()):
        with zipfile.ZipFile(path) as z:
            svg = z.read("documentation/gear_from_above.svg").decode()
            page = z.read("documentation/index.html").decode()
        assert '<img src="gear_from_above.svg"' in page
        root = ET.fromstring(svg)
        texts = " ".join(t.text or "" for t in root.iter("{http://www.w3.org/2000/svg}text"))
        for name in ["ψ", "y₁", "V", *COUPLING, *AIRFRAME, "Fy"]:
            assert name in texts, (path, name)
