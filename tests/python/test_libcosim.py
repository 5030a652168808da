"""The FMU in a second, industrial co-simulation master: the Open Simulation Platform's
libcosim (PyPI libcosimpy), which loads it through FMI Library and steps it on its own
integer-nanosecond clock. psi must equal FMPy's to the last bit for the same steps.

libcosim passes the communication point t_k = (k * step_ns) / 1e9 and the step size
t_(k+1) - t_k (cosim/time.hpp: to_double_time_point, to_double_duration); FMPy's
FMU2Slave is driven with exactly those values here."""
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave

from conftest import vrs, TYRE_CODES

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

# libcosim logs every FMI Library action at debug level.
log_output_level(CosimLogLevel.WARNING)

STEP_NS = 1_000_000
STEPS = 1000
SPEED = 30.0


def libcosim_psi(fmu, model, tyre_model):
    v, psi, tyre = vrs(model, "V", "psi", "tyreModel")
    execution = CosimExecution.from_step_size(STEP_NS)
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=fmu, instance_name="gear"))
    assert execution.real_initial_value(index, v, SPEED)
    assert execution.integer_initial_value(index, tyre, tyre_model)
    observer = CosimObserver.create_last_value()
    assert execution.add_observer(observer)
    out = []
    for _ in range(STEPS):
        assert execution.step()
        out.append(observer.last_real_values(index, [psi])[0])
    return np.array(out)


def fmpy_psi(model, unzipped, tyre_model):
    v, psi, tyre = vrs(model, "V", "psi", "tyreModel")
    fmu = FMU2Slave(guid=model.guid, unzipDirectory=unzipped,
                    modelIdentifier=model.coSimulation.modelIdentifier, instanceName="gear")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setReal([v], [SPEED])
    fmu.setInteger([tyre], [tyre_model])
    fmu.exitInitializationMode()
    out = []
    for k in range(STEPS):
        t0, t1 = (k * STEP_NS) / 1e9, ((k + 1) * STEP_NS) / 1e9
        fmu.doStep(currentCommunicationPoint=t0, communicationStepSize=t1 - t0)
        out.append(fmu.getReal([psi])[0])
    fmu.terminate()
    fmu.freeInstance()
    return np.array(out)


@pytest.mark.parametrize("tyre_model", TYRE_CODES)
def test_libcosim_runs_the_fmu_and_agrees_with_fmpy_to_the_last_bit(fmu, model, unzipped, tyre_model):
    cosim = libcosim_psi(fmu, model, tyre_model)
    reference = fmpy_psi(model, unzipped, tyre_model)
    assert len(cosim) == STEPS
    assert np.array_equal(cosim, reference)
    # Past onset at 30 m/s: a developed oscillation.
    assert np.abs(cosim[-500:]).max() > np.radians(1.0)
