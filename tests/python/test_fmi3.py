"""The FMI 3.0 FMU (fmu/NoseGearShimmy-fmi3.fmu) against independent importers: FMPy's
validator and simulator, and a C master compiled against FMPy's official
fmi3Functions.h; the FMI 2.0 FMU of the same build is the reference its numbers must
equal to the last bit.

Uses fmu/NoseGearShimmy.fmu and fmu/NoseGearShimmy-fmi3.fmu when both exist (as
`bash fmu/build.sh` or `cargo run --release -- fmu` write them), else packages both from
$SHIMMY_BIN and the library next to it into a temporary directory.
"""
import os
import shutil
import struct
import subprocess
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from conftest import ROOT, TYRE_CODES, build_c_master, fmpy_headers, parse_master, shimmy_bin

TIME, DER_V, DER_FZ = 1000, 1001, 1002


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    two = os.path.join(ROOT, "fmu", "NoseGearShimmy.fmu")
    three = os.path.join(ROOT, "fmu", "NoseGearShimmy-fmi3.fmu")
    if not (os.path.isfile(two) and os.path.isfile(three)):
        d = tmp_path_factory.mktemp("fmus")
        two = str(d / "NoseGearShimmy.fmu")
        three = str(d / "NoseGearShimmy-fmi3.fmu")
        subprocess.run([shimmy_bin(), "fmu", "--no-build", "--no-check", "--out", two], check=True)
    assert os.path.isfile(three)
    return two, three


@pytest.fixture(scope="module")
def libraries(fmus, tmp_path_factory):
    """The linux binary of each archive, extracted (the same file in both)."""
    d = tmp_path_factory.mktemp("libs")
    out = []
    for fmu, entry in zip(fmus, ["binaries/linux64/NoseGearShimmy.so",
                                 "binaries/x86_64-linux/NoseGearShimmy.so"]):
        with zipfile.ZipFile(fmu) as z:
            target = d / entry.split("/")[1]
            target.mkdir()
            path = target / "NoseGearShimmy.so"
            path.write_bytes(z.read(entry))
            out.append(str(path))
    return out


def test_validate_fmu_finds_nothing(fmus):
    from fmpy.validation import validate_fmu
    for fmu in fmus:
        assert validate_fmu(fmu) == [], fmu


def test_the_archive_has_the_same_binaries_under_fmi3_platform_names(fmus):
    with zipfile.ZipFile(fmus[0]) as z2, zipfile.ZipFile(fmus[1]) as z3:
        names3 = set(z3.namelist())
        assert "modelDescription.xml" in names3
        assert "documentation/index.html" in names3
        mapping = {"linux64": "x86_64-linux", "win64": "x86_64-windows"}
        bins2 = [n for n in z2.namelist() if n.startswith("binaries/")]
        bins3 = sorted(n for n in names3 if n.startswith("binaries/"))
        assert bins3 == sorted(n.replace(p, mapping[p]) for n in bins2 for p in mapping if f"/{p}/" in n)
        for n in bins2:
            p = n.split("/")[1]
            assert z2.read(n) == z3.read(n.replace(p, mapping[p])), n
        doc = z3.read("documentation/index.html").decode()
        assert "FMI 3.0 Co-Simulation" in doc and "der(V)" in doc


def test_variables_are_those_of_fmi2_with_the_same_attributes(fmus):
    from fmpy import read_model_description
    md2, md3 = (read_model_description(f) for f in fmus)
    assert (md2.fmiVersion, md3.fmiVersion) == ("2.0", "3.0")
    assert md3.coSimulation.modelIdentifier == md2.coSimulation.modelIdentifier == "NoseGearShimmy"
    v3 = {v.name: v for v in md3.modelVariables}
    types = {"Real": "Float64", "Integer": "Int32"}
    for v in md2.modelVariables:
        w = v3.pop(v.name)
        assert w.valueReference == v.valueReference, v.name
        assert types[v.type] == w.type, v.name
        for attr in ["causality", "variability", "initial", "unit", "displayUnit", "min", "max", "start"]:
            a, b = getattr(v, attr), getattr(w, attr)
            if attr in ("min", "max", "start") and a is not None:
                a, b = float(a), float(b)
            assert a == b, (v.name, attr, a, b)
    # FMI 3.0's own: the independent variable and one input per input derivative, after
    # `time` in the inputs' order (V, Fz, then the coupling inputs).
    inputs = [v.name for v in md2.modelVariables if v.causality == "input"]
    assert inputs == ["V", "Fz", "vLat", "yawRate", "steeringAngle", "steeringTorque"]
    assert sorted(v3) == sorted(["time"] + [f"der({n})" for n in inputs])
    assert (v3["time"].valueReference, v3["time"].causality) == (TIME, "independent")
    every = {v.name: v for v in md3.modelVariables}
    for name, vr, of in [(f"der({n})", TIME + 1 + i, n) for i, n in enumerate(inputs)]:
        assert v3[name].valueReference == vr and v3[name].causality == "input"
        d = v3[name].derivative  # FMPy resolves the reference to the variable
        assert getattr(d, "name", d) in (of, every[of].valueReference), (name, d)


def test_capability_flags_say_what_is_provided(fmus):
    with zipfile.ZipFile(fmus[1]) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    cs = root.find("CoSimulation").attrib
    assert root.find("ModelExchange") is None and root.find("ScheduledExecution") is None
    assert cs["canGetAndSetFMUState"] == cs["canSerializeFMUState"] == "true"
    assert cs["canHandleVariableCommunicationStepSize"] == "true"
    assert cs["maxOutputDerivativeOrder"] == "1"
    for off in ["hasEventMode", "providesIntermediateUpdate", "mightReturnEarlyFromDoStep",
                "providesDirectionalDerivatives", "providesAdjointDerivatives",
                "canBeInstantiatedOnlyOncePerProcess", "needsExecutionTool"]:
        assert cs[off] == "false", off


@pytest.mark.parametrize("tyre", TYRE_CODES)
def test_simulate_fmu_gives_the_fmi2_numbers_to_the_bit(fmus, tyre):
    from fmpy import simulate_fmu
    t = np.array([0.0, 1.5])
    u = np.array(list(zip(t, [10.0, 40.0], [9000.0, 9500.0])),
                 dtype=[("time", float), ("V", float), ("Fz", float)])
    out = ["psi", "psiDot", "y", "alpha", "Fy", "Mz"]
    runs = [simulate_fmu(f, stop_time=1.5, output_interval=1e-3, input=u,
                         start_values={"tyreModel": tyre, "sigma": 0.25}, output=out)
            for f in fmus]
    assert len(runs[0]) == len(runs[1]) == 1501
    for name in ["time"] + out:
        assert np.array_equal(runs[0][name].view(np.uint64), runs[1][name].view(np.uint64)), name
    assert np.ptp(runs[1]["psi"]) > 1e-4


@pytest.mark.parametrize("tyre", TYRE_CODES)
def test_fmpy_state_round_trip_and_the_other_standards_state_refused(fmus, tyre, tmp_path):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave
    from fmpy.fmi1 import FMICallException
    md2, md3 = (read_model_description(f) for f in fmus)
    d2, d3 = extract(fmus[0], str(tmp_path / "2")), extract(fmus[1], str(tmp_path / "3"))
    s2 = FMU2Slave(guid=md2.guid, unzipDirectory=d2, modelIdentifier="NoseGearShimmy", instanceName="a")
    s3 = FMU3Slave(guid=md3.guid, unzipDirectory=d3, modelIdentifier="NoseGearShimmy", instanceName="b")
    s2.instantiate()
    s3.instantiate()
    s2.setupExperiment(startTime=0.0)
    s2.enterInitializationMode()
    s3.enterInitializationMode(startTime=0.0)
    s2.setInteger([100], [tyre])
    s3.setInt32([100], [tyre])
    s2.setReal([0], [30.0])
    s3.setFloat64([0], [30.0])
    s2.exitInitializationMode()
    s3.exitInitializationMode()
    h, psi2, psi3 = 1e-3, [], []
    for k in range(400):
        if k == 200:
            b2 = s2.serializeFMUState(s2.getFMUState())
            b3 = s3.serializeFMUState(s3.getFMUState())
        # A ramp from k = 100 on: FMI 2.0's input derivative, FMI 3.0's der(V).
        if k == 100:
            s2.setRealInputDerivatives([0], [1], [5.0])
            s3.setFloat64([DER_V], [5.0])
        s2.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        s3.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        psi2.append(s2.getReal([2])[0])
        psi3.append(s3.getFloat64([2])[0])
    assert psi2 == psi3
    assert s3.getFloat64([0, TIME, DER_V]) == [s2.getReal([0])[0], 400 * h, 5.0]
    s3.setFMUState(s3.deserializeFMUState(b3))
    again = []
    for k in range(200, 400):
        s3.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        again.append(s3.getFloat64([2])[0])
    assert again == psi3[200:]
    with pytest.raises(FMICallException):
        s3.deserializeFMUState(b2)
    with pytest.raises(FMICallException):
        s2.deserializeFMUState(b3)
    for s in (s2, s3):
        s.terminate()
        s.freeInstance()


def test_a_step_past_the_work_ceiling_returns_early_where_the_importer_allows_it(fmus, tmp_path):
    """maxEvaluationsPerStep bounds the work of one call however long the step: through
    FMPy's FMU3Slave instantiated with earlyReturnAllowed, a 20 s step at a ceiling of
    1e5 evaluations (about 6 s of simulated time each) returns early, fmi3OK, with
    lastSuccessfulTime where it stopped; stepping on from there reaches 20 s with psi to
    the bit of one uninterrupted step. Instantiated without earlyReturnAllowed the same
    step is not completed."""
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave
    from fmpy.fmi1 import FMICallException
    md = read_model_description(fmus[1])
    vr = {v.name: v.valueReference for v in md.modelVariables}
    directory = extract(fmus[1], str(tmp_path / "3"))

    def slave(name, early, ceiling):
        s = FMU3Slave(guid=md.guid, unzipDirectory=directory, modelIdentifier="NoseGearShimmy",
                      instanceName=name)
        s.instantiate(earlyReturnAllowed=early)
        s.enterInitializationMode(startTime=0.0)
        s.setFloat64([vr["V"], vr["maxEvaluationsPerStep"]], [30.0, ceiling])
        s.exitInitializationMode()
        return s

    target = 20.0
    pieces = slave("pieces", True, 1e5)
    t, stops = 0.0, []
    while True:
        event, terminate, early, last = pieces.doStep(t, target - t)
        assert not event and not terminate
        if not early:
            assert last == pytest.approx(target, rel=1e-12)  # t + (target - t)
            end = last
            break
        assert t < last < target
        stops.append(last)
        t = last
    assert len(stops) >= 2, stops
    whole = slave("whole", False, 4e7)
    assert whole.doStep(0.0, end)[2] is False
    assert pieces.getFloat64([vr["psi"]]) == whole.getFloat64([vr["psi"]])
    refused = slave("refused", False, 1e5)
    with pytest.raises(FMICallException):
        refused.doStep(0.0, end)
    for s in (whole, pieces):
        s.terminate()
        s.freeInstance()


def test_the_c_master_on_fmi3functions_h_gives_the_fmi2_c_masters_bits(fmus, libraries, tmp_path):
    from fmpy import read_model_description
    assert os.path.isfile(os.path.join(fmpy_headers(), "fmi3Functions.h"))
    md2, md3 = (read_model_description(f) for f in fmus)
    master2, master3 = (build_c_master(tmp_path, "cc", name) for name in ("master", "master3"))
    for tyre in TYRE_CODES:
        args = [str(tyre), "30", "1", "0.001"]
        o2 = subprocess.run([master2, libraries[0], md2.guid, *args], capture_output=True, text=True, check=True)
        o3 = subprocess.run([master3, libraries[1], md3.guid, *args], capture_output=True, text=True)
        assert o3.returncode == 0, o3.stderr[-2000:]
        r2, r3 = parse_master(o2.stdout), parse_master(o3.stdout)
        assert r3["ok"] and r3["symbols"] == 75 and r3["replayed"] == 500
        # One 1 s step at a ceiling of 5000 evaluations: early returns, then the bits of
        # an uninterrupted step (the master checks them).
        assert r3["early_returns"] >= 2, r3
        assert len(r3["psi"]) == 1000
        assert np.array_equal(r2["psi"].view(np.uint64), r3["psi"].view(np.uint64)), tyre
        for what in ["unknown-value-reference", "null-value-array", "null-reference-array",
                     "nan-speed", "corrupted-state"]:
            assert r3["refused"][what] == r2["refused"][what] == (3, 1), what
        assert r3["refused"]["n-values"] == r3["refused"]["event-mode"] == (3, 1)
        assert r3["other_messages"] == 0
        assert "instantiated wrong-token NULL 1" in o3.stdout
        assert "instantiated model-exchange NULL 1" in o3.stdout
