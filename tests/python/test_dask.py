"""The Dask routes (dask.distributed): a study split into chunks on two worker processes
gives the local run's table exactly, and the FMU co-simulation scenarios of
examples/dask_fmu_scenarios.py run by FMPy on the workers give the in-process results.

One LocalCluster (two worker processes, one thread each, on the loopback address) serves
every test of this file: starting it takes a few seconds.
"""
import importlib.util
import os

import numpy as np
import pytest

from conftest import ROOT

import distributed  # noqa: E402  (pinned in requirements.txt: a missing one fails the run, not skips it)
import nose_gear_shimmy as ngs  # noqa: E402
from nose_gear_shimmy import distributed as ngd  # noqa: E402


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1",
        dashboard_address=None, silence_logs=40,
    )
    c = distributed.Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def assert_tables_equal(got, want):
    assert list(got) == list(want)
    for name in want:
        if isinstance(want[name], list):
            assert got[name] == want[name], name
        else:
            assert got[name].dtype == want[name].dtype, name
            # The same doubles, bit for bit (NaN included).
            assert np.array_equal(got[name].view(np.uint64) if got[name].dtype == np.float64 else got[name],
                                  want[name].view(np.uint64) if want[name].dtype == np.float64 else want[name]), name


DESIGN = dict(vary={"sigma": (0.2, 0.4), "cvs": (8e5, 1.6e6)}, samples=23, design="lhs", seed=3)
OPTIONS = dict(tyre="von-schlippe", set={"vonSchlippeKinematics": 2}, speed_from=5, speed_to=80)


def test_the_cluster_has_two_worker_processes(client):
    workers = client.scheduler_info()["workers"]
    assert len(workers) == 2
    assert all(w["nthreads"] == 1 for w in workers.values())
    pids = set(client.run(os.getpid).values())
    assert len(pids) == 2 and os.getpid() not in pids


def test_a_distributed_study_equals_the_local_run(client):
    local = ngs.study(**DESIGN, **OPTIONS)
    local_csv = ngs.study(**DESIGN, **OPTIONS, output="csv")
    # Uneven chunks: 5 tasks of 5, 5, 5, 5 and 3 cases.
    gathered = ngd.study(client, **DESIGN, **OPTIONS, chunk_size=5)
    assert_tables_equal(gathered, local)
    assert gathered["case"].tolist() == list(range(1, 24))
    assert ngd.study(client, **DESIGN, **OPTIONS, output="csv") == local_csv  # default chunks


def test_a_distributed_study_of_a_case_file_equals_the_local_run(client, tmp_path):
    import pandas as pd
    cases = tmp_path / "cases.csv"
    cases.write_text(
        "# a comment line\ntyre,sigma,c\nsomieski,0.3,\nvon-schlippe,0.25,5\n2,,8\n"
        "magic-formula,0.35,20\nsomieski,-1,\nsomieski,nan,\n,0.28,12\n"
    )
    local = ngs.study(cases, amplitude_at=[30])
    gathered = ngd.study(client, cases, amplitude_at=[30], chunk_size=2)
    assert_tables_equal(gathered, local)
    assert gathered["status"].count("invalid") == 2
    frame = ngd.study(client, cases, amplitude_at=[30], chunk_size=3, output="frame")
    pd.testing.assert_frame_equal(frame, ngs.study(cases, amplitude_at=[30], output="frame"))


def test_chunks_keep_their_case_numbers():
    chunks = ngd.chunk_cases(**DESIGN, chunk_size=10)
    assert [first for first, _ in chunks] == [1, 11, 21]
    assert [len(c["sigma"]) for _, c in chunks] == [10, 10, 3]
    design = ngs.design_cases(DESIGN["vary"], samples=23, seed=3)
    assert np.array_equal(np.concatenate([c["cvs"] for _, c in chunks]), design["cvs"])


def load_example(name):
    path = os.path.join(ROOT, "examples", f"{name}.py")
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_fmu_scenarios_run_with_fmpy_on_the_workers(client, fmu):
    example = load_example("dask_fmu_scenarios")
    scenarios = [
        dict(name="taxi 15 m/s", duration=1.5, speed=[(0.0, 15.0), (1.5, 15.0)],
             load=[(0.0, 9000.0), (1.5, 9000.0)]),
        dict(name="taxi 30 m/s", duration=1.5, speed=[(0.0, 30.0), (1.5, 30.0)],
             load=[(0.0, 9000.0), (1.5, 9000.0)]),
        dict(name="roll-out, touchdown", duration=1.5, speed=[(0.0, 40.0), (1.5, 25.0)],
             load=[(0.0, 0.0), (0.3, 9000.0), (1.5, 9000.0)]),
        dict(name="von Schlippe ramp", duration=1.0, speed=[(0.0, 10.0), (1.0, 40.0)],
             load=[(0.0, 9000.0), (1.0, 9000.0)], start_values={"tyreModel": 2}),
    ]
    rows = example.run_scenarios(client, fmu, scenarios)
    assert [r["scenario"] for r in rows] == [s["name"] for s in scenarios]
    with open(fmu, "rb") as f:
        fmu_bytes = f.read()
    in_process = [example.run_scenario(fmu_bytes, s) for s in scenarios]
    assert rows == in_process
    by_name = {r["scenario"]: r for r in rows}
    # Below the Somieski onset (18.64 m/s) the 1 degree disturbance decays; above it, shimmy grows.
    assert by_name["taxi 15 m/s"]["last_quarter_s_psi_deg"] < 0.1
    assert by_name["taxi 30 m/s"]["last_quarter_s_psi_deg"] > 5
