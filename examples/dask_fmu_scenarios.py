#!/usr/bin/env python3
"""A batch of co-simulation scenarios of the FMU (fmu/NoseGearShimmy.fmu) on Dask workers,
each run by FMPy: speed and vertical-load profiles of a ground run (taxiing, take-off roll,
landing roll-out, a rough runway), one task per scenario, the summaries gathered into one
table.

    bash fmu/build.sh        # or: cargo run --release -- fmu
    .venv/bin/python examples/dask_fmu_scenarios.py                       # LocalCluster, 2 workers
    .venv/bin/python examples/dask_fmu_scenarios.py --scheduler tcp://HOST:8786 --fmu fmu/NoseGearShimmy.fmu

The FMU is read once on the client and sent to the workers with the tasks (scattered once
to every worker), so the workers need no shared file system: only `fmpy`, `numpy` and
`distributed`. Each worker unpacks it once, into its own temporary directory.

A scenario is a dict: `name`, `duration` (s), `speed` and `load`, each a list of
`(time, value)` points of a piecewise-linear profile (m/s and N; FMPy interpolates the FMU
inputs `V` and `Fz` linearly between them), and optionally `start_values` (FMU parameters
such as `tyreModel`, `sigma`, `psi0`) and `output_interval` (s, default 1 ms).
"""
import argparse
import hashlib
import os
import sys
import tempfile
import time
import zipfile

import numpy as np

#: Scenarios of a ground run: speed (m/s) and load (N) profiles over time (s).
SCENARIOS = [
    dict(name="taxi 15 m/s", duration=2.0,
         speed=[(0.0, 15.0), (2.0, 15.0)], load=[(0.0, 9000.0), (2.0, 9000.0)]),
    dict(name="taxi 30 m/s", duration=2.0,
         speed=[(0.0, 30.0), (2.0, 30.0)], load=[(0.0, 9000.0), (2.0, 9000.0)]),
    dict(name="take-off roll 10-60 m/s, nose unloading", duration=4.0,
         speed=[(0.0, 10.0), (4.0, 60.0)], load=[(0.0, 9000.0), (3.0, 9000.0), (4.0, 2000.0)]),
    dict(name="landing roll-out 60-10 m/s, nose touchdown", duration=4.0,
         speed=[(0.0, 60.0), (4.0, 10.0)], load=[(0.0, 0.0), (0.3, 9000.0), (4.0, 9000.0)]),
    dict(name="rough runway 25 m/s", duration=3.0,
         speed=[(0.0, 25.0), (3.0, 25.0)],
         load=[(t, 9000.0 + 2500.0 * np.sin(2 * np.pi * 3.0 * t)) for t in np.linspace(0.0, 3.0, 61)]),
    dict(name="von Schlippe tyre, take-off roll 10-60 m/s", duration=4.0,
         speed=[(0.0, 10.0), (4.0, 60.0)], load=[(0.0, 9000.0), (4.0, 9000.0)],
         start_values={"tyreModel": 2}),
]


def input_signal(scenario):
    """The FMPy input: a structured array (time, V, Fz) on the union of the profiles' times."""
    speed = np.array(scenario["speed"], dtype=float)
    load = np.array(scenario["load"], dtype=float)
    times = np.union1d(speed[:, 0], load[:, 0])
    signal = np.zeros(times.size, dtype=[("time", float), ("V", float), ("Fz", float)])
    signal["time"] = times
    signal["V"] = np.interp(times, speed[:, 0], speed[:, 1])
    signal["Fz"] = np.interp(times, load[:, 0], load[:, 1])
    return signal


_UNPACKED = {}


def unpacked(fmu_bytes):
    """The FMU unpacked once per process (keyed by its hash): the directory FMPy runs."""
    key = hashlib.sha256(fmu_bytes).hexdigest()
    if key not in _UNPACKED:
        d = tempfile.mkdtemp(prefix=f"ngs-fmu-{key[:12]}-")
        path = os.path.join(d, "NoseGearShimmy.fmu")
        with open(path, "wb") as f:
            f.write(fmu_bytes)
        with zipfile.ZipFile(path) as z:
            z.extractall(os.path.join(d, "unzipped"))
        _UNPACKED[key] = os.path.join(d, "unzipped")
    return _UNPACKED[key]


def run_scenario(fmu_bytes, scenario):
    """One co-simulation with FMPy; returns its summary (one row of the table)."""
    from fmpy import simulate_fmu

    h = scenario.get("output_interval", 1e-3)
    duration = scenario["duration"]
    r = simulate_fmu(
        unpacked(fmu_bytes),
        stop_time=duration,
        output_interval=h,
        input=input_signal(scenario),
        start_values=dict(scenario.get("start_values", {})),
        output=["psi", "Fy", "Mz", "V", "Fz"],
    )
    t, psi = r["time"], np.degrees(r["psi"])
    peak = int(np.argmax(np.abs(psi)))
    window = max(1, int(round(0.25 / h)))
    return {
        "scenario": scenario["name"],
        "duration_s": float(duration),
        "samples": int(t.size),
        "peak_psi_deg": float(np.abs(psi[peak])),
        "peak_time_s": float(t[peak]),
        "first_quarter_s_psi_deg": float(np.abs(psi[:window]).max()),
        "last_quarter_s_psi_deg": float(np.abs(psi[-window:]).max()),
        "peak_Fy_N": float(np.abs(r["Fy"]).max()),
        "peak_Mz_Nm": float(np.abs(r["Mz"]).max()),
        "final_V": float(r["V"][-1]),
        "final_Fz": float(r["Fz"][-1]),
        "psi_checksum": hashlib.sha256(np.ascontiguousarray(r["psi"]).tobytes()).hexdigest()[:16],
    }


def run_scenarios(client, fmu_path, scenarios):
    """Every scenario as one task on the client's workers; the summaries in scenario order."""
    if __name__ != "__main__":
        # Imported as a module: the workers import it by name, so send them this file
        # (run as a script, its functions travel by value with the tasks).
        client.upload_file(os.path.abspath(__file__))
    with open(fmu_path, "rb") as f:
        fmu_bytes = f.read()
    shipped = client.scatter(fmu_bytes, broadcast=True)
    futures = [client.submit(run_scenario, shipped, s, pure=False) for s in scenarios]
    return client.gather(futures)


def main(argv=None):
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scheduler", help="address of a running scheduler; default: a LocalCluster")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--fmu", default=os.path.join(root, "fmu", "NoseGearShimmy.fmu"))
    ap.add_argument("--csv", help="write the table here")
    a = ap.parse_args(argv)
    if not os.path.isfile(a.fmu):
        sys.exit(f"{a.fmu} not found: build it with `bash fmu/build.sh` or `cargo run --release -- fmu`")

    from distributed import Client, LocalCluster

    if a.scheduler:
        cluster, client = None, Client(a.scheduler)
    else:
        cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        started = time.perf_counter()
        rows = run_scenarios(client, a.fmu, SCENARIOS)
        seconds = time.perf_counter() - started
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    columns = list(rows[0])
    lines = [",".join(columns)] + [",".join(str(r[c]) for c in columns) for r in rows]
    text = "\n".join(lines) + "\n"
    if a.csv:
        with open(a.csv, "w") as f:
            f.write(text)
    for r in rows:
        print(f"{r['scenario']:45s} peak |psi| {r['peak_psi_deg']:8.4f} deg at {r['peak_time_s']:.3f} s, "
              f"last 0.25 s {r['last_quarter_s_psi_deg']:8.4f} deg, peak |Fy| {r['peak_Fy_N']:9.1f} N")
    print(f"{len(rows)} scenarios in {seconds:.3f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
