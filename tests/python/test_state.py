"""FMU state, reset and threads through FMPy's low-level FMU2Slave API."""
import threading

import pytest

from conftest import Slave, vrs, TYRE_CODES

H = 1e-3


@pytest.mark.parametrize("tyre", TYRE_CODES)
def test_get_set_state_mid_run_is_bit_identical(model, unzipped, tyre):
    s = Slave(model, unzipped, reals={"V": 30.0}, ints={"tyreModel": tyre})
    s.run(300, H)
    t_mid = s.t
    state = s.fmu.getFMUstate()
    uninterrupted = s.run(500, H)
    # Disturb the instance, then restore.
    s.fmu.setReal(vrs(model, "V"), [12.0])
    s.run(50, H)
    s.fmu.setFMUstate(state)
    s.t = t_mid
    assert s.run(500, H) == uninterrupted
    s.fmu.freeFMUstate(state)
    s.close()


@pytest.mark.parametrize("tyre", TYRE_CODES)
def test_serialize_deserialize_mid_run_is_bit_identical(model, unzipped, tyre):
    a = Slave(model, unzipped, name="a", reals={"V": 30.0}, ints={"tyreModel": tyre})
    a.run(300, H)
    state = a.fmu.getFMUstate()
    blob = a.fmu.serializeFMUstate(state)
    a.fmu.freeFMUstate(state)
    t_mid = a.t
    uninterrupted = a.run(500, H)
    assert bytes(blob[:4]) == b"NGS1"
    # A different instance, deliberately set up differently, continues from the blob.
    b = Slave(model, unzipped, name="b", reals={"V": 5.0}, ints={"tyreModel": TYRE_CODES[(TYRE_CODES.index(tyre) + 1) % len(TYRE_CODES)]})
    restored = b.fmu.deSerializeFMUstate(blob)
    b.fmu.setFMUstate(restored)
    b.fmu.freeFMUstate(restored)
    b.t = t_mid
    assert b.run(500, H) == uninterrupted
    a.close()
    b.close()


def test_reset_then_rerun_is_identical(model, unzipped):
    s = Slave(model, unzipped, reals={"V": 30.0, "e": 0.12}, ints={"tyreModel": 2})
    first = s.run(700, H)
    s.fmu.reset()
    s.init()
    second = s.run(700, H)
    assert first == second
    s.close()


def test_reset_restores_start_values(model, unzipped):
    s = Slave(model, unzipped, reals={"V": 17.0, "e": 0.12})
    s.run(10, H)
    s.fmu.reset()
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    starts = {v.name: float(v.start) for v in model.modelVariables if v.name in ("V", "e")}
    assert s.fmu.getReal(vrs(model, "V", "e")) == [starts["V"], starts["e"]]
    s.fmu.exitInitializationMode()
    s.close()


def test_two_instances_in_two_threads_equal_serial_runs(model, unzipped):
    configs = [({"V": 30.0}, {"tyreModel": 1}), ({"V": 25.0}, {"tyreModel": 2})]
    serial = []
    for i, (r, n) in enumerate(configs):
        s = Slave(model, unzipped, name=f"serial{i}", reals=r, ints=n)
        serial.append(s.run(2000, H))
        s.close()
    results = [None, None]
    errors = []
    barrier = threading.Barrier(2)

    def work(i):
        try:
            r, n = configs[i]
            s = Slave(model, unzipped, name=f"thread{i}", reals=r, ints=n)
            barrier.wait()
            results[i] = s.run(2000, H)
            s.close()
        except Exception as e:  # reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert results[0] == serial[0]
    assert results[1] == serial[1]
    assert serial[0] != serial[1]
