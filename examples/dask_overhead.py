#!/usr/bin/env python3
"""The Dask route's overhead against the local run, on this machine (a benchmark, not a
test: it prints the figures and asserts nothing but the equality of the tables).

    .venv/bin/python examples/dask_overhead.py                  # the defaults below
    .venv/bin/python examples/dask_overhead.py --repeat 5 --workers 2

For each study it times the local run (`nose_gear_shimmy.study`, one process, rayon on
--workers threads) and the same study through `nose_gear_shimmy.distributed.study` on a
LocalCluster of --workers processes with one thread each (the default chunking, about
four tasks per worker thread, and a fine one of --small-chunk cases per task); best of
--repeat runs each. The cluster's start-up is timed apart: a real cluster pays it once.
"""
import argparse
import time

import nose_gear_shimmy as ngs
from distributed import Client, LocalCluster
from nose_gear_shimmy import distributed as ngd


def best(f, repeat):
    times, result = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        result = f()
        times.append(time.perf_counter() - t)
    return min(times), result


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--somieski", type=int, default=10000, help="Somieski cases (default 10000)")
    ap.add_argument("--von-schlippe", type=int, default=400, help="von Schlippe cases (default 400)")
    ap.add_argument("--small-chunk", type=int, default=50, help="cases per task of the fine chunking")
    a = ap.parse_args(argv)

    studies = [
        ("Somieski", dict(vary={"sigma": (0.25, 0.35), "cvs": (1e6, 1.5e6)}, samples=a.somieski, seed=1)),
        ("von Schlippe", dict(vary={"sigma": (0.2, 0.4), "cvs": (8e5, 1.6e6)}, samples=a.von_schlippe, seed=1,
                              tyre="von-schlippe", set={"vonSchlippeKinematics": 2})),
    ]
    t = time.perf_counter()
    cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=40)
    client = Client(cluster)
    client.run(lambda: __import__("nose_gear_shimmy"))  # the workers import the package once
    start_up = time.perf_counter() - t
    print(f"LocalCluster of {a.workers} worker processes (1 thread each): started in {start_up:.2f} s")
    print(f"{'study':14s} {'cases':>6s} {'local':>9s} {'dask':>9s} {'overhead':>9s} "
          f"{'dask, ' + str(a.small_chunk) + '/task':>14s} {'overhead':>9s} {'per task':>9s}")
    try:
        for name, kwargs in studies:
            n = kwargs["samples"]
            local_s, local = best(lambda: ngs.study(**kwargs, threads=a.workers, output="csv"), a.repeat)
            dask_s, gathered = best(lambda: ngd.study(client, **kwargs, output="csv"), a.repeat)
            small_s, small = best(lambda: ngd.study(client, **kwargs, chunk_size=a.small_chunk, output="csv"),
                                  a.repeat)
            assert gathered == local and small == local, f"{name}: the Dask table differs from the local one"
            tasks = -(-n // a.small_chunk)
            per_task_ms = 1e3 * (small_s - local_s) * a.workers / tasks
            print(f"{name:14s} {n:6d} {local_s:8.3f}s {dask_s:8.3f}s {dask_s / local_s:8.2f}x "
                  f"{small_s:13.3f}s {small_s / local_s:8.2f}x {per_task_ms:7.2f}ms")
    finally:
        client.close()
        cluster.close()
    print("overhead = Dask time / local time (same cases, same table); per task = the fine "
          "chunking's extra time per task per worker")


if __name__ == "__main__":
    main()
