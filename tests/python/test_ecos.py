"""The FMU in a third co-simulation master: ecos (Vico), through its Python binding ecospy,
which loads FMUs with its own FMI layer (fmilibcpp over fmi4c) for FMI 2.0 and FMI 3.0
alike. psi must equal FMPy's to the last bit for the same communication points.

ecos' fixed-step algorithm keeps its clock as a double and advances it by adding the step
size: it calls doStep(t_k, h) with t_0 = start time and t_(k+1) = t_k + h, the step size
always h itself (src/ecos/algorithm/fixed_step_algorithm.cpp, src/ecos/simulation.cpp).
FMPy is driven with exactly those values here, and the clock ecos reports after each step
must be the one FMPy was given.

Inputs and parameters go through an ecos parameter set applied in ecos' initialisation
(after enterInitializationMode, as FMPy sets them here); ecos only warns about a name it
does not know, so the values are read back from the instance before stepping.

ecospy's native library needs Debian's libtbb12 (tests/run_all.sh installs it)."""
import os
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from conftest import fmu3_path, vrs, TYRE_CODES

from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure

# ecos logs every instance's creation and initialisation at info level.
EcosLib.set_log_level("warn")

STEP = 1e-3
STEPS = 1000
SPEED = 30.0
LOAD = 9000.0
INSTANCE = "gear"


@pytest.fixture(scope="module")
def fmi3(tmp_path_factory):
    """The FMI 3.0 archive beside the FMI 2.0 one, its model description and a directory it
    is unpacked into for FMPy."""
    path = fmu3_path()
    if not os.path.isfile(path):
        pytest.fail(f"{path} not found: build both FMUs with `bash fmu/build.sh`")
    d = tmp_path_factory.mktemp("ecos-fmi3")
    with zipfile.ZipFile(path) as z:
        z.extractall(d)
    return path, read_model_description(path), str(d)


def ecos_run(fmu, tyre_model):
    """psi after every one of STEPS steps of STEP, and the time ecos reports after each."""
    with EcosSimulationStructure() as structure:
        structure.add_model(INSTANCE, fmu)
        structure.add_parameter_set("case", {f"{INSTANCE}::V": SPEED, f"{INSTANCE}::Fz": LOAD,
                                             f"{INSTANCE}::tyreModel": tyre_model})
        with EcosSimulation(structure=structure, step_size=STEP) as sim:
            assert sim.init(start_time=0.0, parameter_set="case")
            assert sim.get_real(f"{INSTANCE}::V") == SPEED
            assert sim.get_real(f"{INSTANCE}::Fz") == LOAD
            assert sim.get_integer(f"{INSTANCE}::tyreModel") == tyre_model
            assert sim.get_time() == 0.0
            psi, times = [], []
            for _ in range(STEPS):
                times.append(sim.step())
                psi.append(sim.get_real(f"{INSTANCE}::psi"))
            assert sim.get_time() == times[-1]
            sim.terminate()
    return np.array(psi), np.array(times)


def fmpy_run(slave, set_real, set_int, get_real, model, tyre_model):
    """Drives an instantiated FMPy slave in initialisation mode to the end, on ecos' clock."""
    v, fz, psi, tyre = vrs(model, "V", "Fz", "psi", "tyreModel")
    set_real([v, fz], [SPEED, LOAD])
    set_int([tyre], [tyre_model])
    slave.exitInitializationMode()
    out, times, t = [], [], 0.0
    for _ in range(STEPS):
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
        t = t + STEP
        times.append(t)
        out.append(get_real([psi])[0])
    slave.terminate()
    slave.freeInstance()
    return np.array(out), np.array(times)


def fmpy2_run(model, unzipped, tyre_model):
    slave = FMU2Slave(guid=model.guid, unzipDirectory=unzipped,
                      modelIdentifier=model.coSimulation.modelIdentifier, instanceName=INSTANCE)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    return fmpy_run(slave, slave.setReal, slave.setInteger, slave.getReal, model, tyre_model)


def fmpy3_run(model, unzipped, tyre_model):
    slave = FMU3Slave(guid=model.guid, unzipDirectory=unzipped,
                      modelIdentifier=model.coSimulation.modelIdentifier, instanceName=INSTANCE)
    slave.instantiate()
    slave.enterInitializationMode(startTime=0.0)
    return fmpy_run(slave, slave.setFloat64, slave.setInt32, slave.getFloat64, model, tyre_model)


def assert_same_run(ecos, reference):
    (psi, times), (psi_ref, times_ref) = ecos, reference
    assert len(psi) == len(psi_ref) == STEPS
    # The same communication points: ecos' clock is the one FMPy was driven on.
    assert np.array_equal(times.view(np.uint64), times_ref.view(np.uint64))
    assert np.array_equal(psi.view(np.uint64), psi_ref.view(np.uint64))
    # Past onset at 30 m/s: a developed oscillation, not a run that stayed at rest.
    assert np.abs(psi[-500:]).max() > np.radians(1.0)


@pytest.mark.parametrize("tyre_model", TYRE_CODES)
def test_ecos_runs_the_fmi2_fmu_and_agrees_with_fmpy_to_the_last_bit(fmu, model, unzipped, tyre_model):
    assert model.fmiVersion == "2.0"
    assert_same_run(ecos_run(fmu, tyre_model), fmpy2_run(model, unzipped, tyre_model))


@pytest.mark.parametrize("tyre_model", TYRE_CODES)
def test_ecos_runs_the_fmi3_fmu_and_agrees_with_fmpy_to_the_last_bit(fmi3, tyre_model):
    path, model, unzipped = fmi3
    assert model.fmiVersion == "3.0"
    assert_same_run(ecos_run(path, tyre_model), fmpy3_run(model, unzipped, tyre_model))

