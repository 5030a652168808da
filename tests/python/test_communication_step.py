"""A speed ramp through onset, driven by FMPy's FMU2Slave with 1, 10 and 50 ms
communication steps: V = 10 + 3t m/s given exactly (its value and slope, through
fmi2SetRealInputDerivatives, at every communication point), Fz = 9000 N, psi0 = 1 deg,
default parameters and tolerance. Compared on the common 50 ms grid."""
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

from conftest import vrs, TYRE_CODES


def ramp(model, unzipped, tyre_model, h, duration=10.0, grid=0.05):
    fmu = FMU2Slave(guid=model.guid, unzipDirectory=unzipped,
                    modelIdentifier=model.coSimulation.modelIdentifier, instanceName="ramp")
    fmu.instantiate()
    v, fz, psi, psi0, tyre = vrs(model, "V", "Fz", "psi", "psi0", "tyreModel")
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setInteger([tyre], [tyre_model])
    fmu.setReal([psi0, v, fz], [np.radians(1.0), 10.0, 9000.0])
    fmu.exitInitializationMode()
    n, every = round(duration / h), round(grid / h)
    out = [fmu.getReal([psi])[0]]
    for k in range(n):
        t = k * h
        fmu.setReal([v], [10.0 + 3.0 * t])
        fmu.setRealInputDerivatives([v], [1], [3.0])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=(k + 1) * h - t)
        if (k + 1) % every == 0:
            out.append(fmu.getReal([psi])[0])
    fmu.terminate()
    fmu.freeInstance()
    return np.array(out)


@pytest.mark.parametrize("tyre_model", TYRE_CODES)
def test_the_ramp_through_onset_does_not_depend_on_the_communication_step(model, unzipped, tyre_model):
    runs = {h: ramp(model, unzipped, tyre_model, h) for h in (1e-3, 1e-2, 5e-2)}
    assert np.abs(runs[1e-3]).max() > 0.3, "the ramp passes onset and a cycle grows"
    for a, b in ((1e-3, 1e-2), (1e-2, 5e-2), (1e-3, 5e-2)):
        d = np.abs(runs[a] - runs[b]).max()
        assert d < 1e-5, f"{a} s vs {b} s steps: max |dpsi| = {d:.3g} rad"
