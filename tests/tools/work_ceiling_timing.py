"""Wall time of one DoStep that asks for far more work than the per-call ceiling
(`maxEvaluationsPerStep`, default 4e7 right-hand-side evaluations) allows, for the
default model and the costliest admissible corners: how long a hostile importer can
block itself. A measurement to read, not a test (wall time depends on the machine).

usage: .venv/bin/python tests/tools/work_ceiling_timing.py [FMU]
"""
import time, fmpy
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
import sys
fmu = sys.argv[1] if len(sys.argv) > 1 else "fmu/NoseGearShimmy.fmu"
md = read_model_description(fmu); vr = {v.name: v.valueReference for v in md.modelVariables}
d = extract(fmu)
for label, ints, reals, step in [
    ("default, Somieski, 30 m/s", {}, {"V": 30.0}, 1e5),
    ("default, 1e300 s step", {}, {"V": 30.0}, 1e300),
    ("von Schlippe, 100 m/s, Iz 1e-6, tolerance 1e-14", {"tyreModel": 2}, {"V": 100.0, "Iz": 1e-6, "tolerance": 1e-14}, 1e5),
    ("Somieski, b1 = 1e12", {}, {"V": 30.0, "b1": 1e12}, 1e5),
]:
    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier="NoseGearShimmy", instanceName="t")
    s.instantiate(); s.setupExperiment(startTime=0.0); s.enterInitializationMode()
    for k, v in ints.items(): s.setInteger([vr[k]], [v])
    for k, v in reals.items(): s.setReal([vr[k]], [v])
    s.exitInitializationMode()
    t0 = time.perf_counter()
    try:
        s.doStep(0.0, step); status = "OK"
    except Exception as e:
        status = "Discard"
    wall = time.perf_counter() - t0
    reached = s.getRealStatus(2) if status != "OK" else step
    print(f"{label}: DoStep(0, {step:g}) -> {status} after {wall:.2f} s wall, reached t = {reached:.6g} s")
    s.freeInstance()
