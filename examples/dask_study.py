#!/usr/bin/env python3
"""A `shimmy study` on a Dask cluster: the cases are split into chunks, each chunk is one
task calling the `nose_gear_shimmy` package on a worker, and the rows are gathered into
one table (the local run's table, and `shimmy study`'s CSV byte for byte).

    # on this machine (a LocalCluster of --workers processes, one thread each):
    .venv/bin/python examples/dask_study.py --vary sigma=0.25:0.35 --vary cvs=1e6:1.5e6 \\
        --samples 2000 --seed 1 --tyre von-schlippe --out results.csv
    # on a cluster: start `dask scheduler` on one machine and `dask worker tcp://HOST:8786`
    # on each of the others (each with nose-gear-shimmy, numpy and distributed installed), then
    .venv/bin/python examples/dask_study.py --scheduler tcp://HOST:8786 --vary sigma=0.25:0.35 ...

The options are `shimmy study`'s (`--cases FILE` or `--vary`/`--samples`/`--design`/`--seed`,
`--tyre`, `--set NAME=VALUE`, `--from`, `--to`, `--load`, `--amplitude-at`), plus
`--chunk-size` (cases per task).
"""
import argparse
import sys
import time

from distributed import Client, LocalCluster

from nose_gear_shimmy import distributed as ngd


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scheduler", help="address of a running scheduler (tcp://HOST:8786); default: a LocalCluster")
    ap.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    ap.add_argument("--cases", help="CSV file of cases (as shimmy study --cases)")
    ap.add_argument("--vary", action="append", default=None, metavar="NAME=LO:HI[:N]")
    ap.add_argument("--samples", type=int)
    ap.add_argument("--design", choices=["lhs", "sobol", "grid"])
    ap.add_argument("--seed", type=int)
    ap.add_argument("--tyre", default="somieski")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--from", dest="speed_from", type=float, default=1.0)
    ap.add_argument("--to", dest="speed_to", type=float, default=150.0)
    ap.add_argument("--load", type=float, default=9000.0)
    ap.add_argument("--amplitude-at", type=lambda s: [float(v) for v in s.split(",")], default=None)
    ap.add_argument("--chunk-size", type=int, help="cases per task (default: about 4 tasks per worker thread)")
    ap.add_argument("--out", help="write the CSV here (default: standard output)")
    a = ap.parse_args(argv)

    if a.scheduler:
        cluster, client = None, Client(a.scheduler)
    else:
        cluster = LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        started = time.perf_counter()
        text = ngd.study(
            client, a.cases, vary=a.vary, samples=a.samples, design=a.design, seed=a.seed,
            chunk_size=a.chunk_size, tyre=a.tyre, set=a.set, speed_from=a.speed_from,
            speed_to=a.speed_to, load=a.load, amplitude_at=a.amplitude_at, output="csv",
        )
        seconds = time.perf_counter() - started
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    rows = text.count("\n") - 1
    if a.out:
        with open(a.out, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    workers = "a LocalCluster" if cluster is not None else a.scheduler
    print(f"{rows} cases on {workers} in {seconds:.3f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
