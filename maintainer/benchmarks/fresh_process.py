"""Run one benchmark configuration in a fresh Python process (or processes).

OMP_NUM_THREADS is read when the OpenMP runtime starts, so each thread count
needs its own process: the benchmark script calls itself with --worker and a
JSON configuration, and the worker prints its JSON result. With ranks > 1
the workers are started by mpiexec, and rank 0 prints (the others print to
os.devnull, see cellflow.mpi).
"""

import json
import os
import shutil
import subprocess
import sys


def run(script, config, threads, ranks=1):
    """The result of ``script --worker config`` on ``threads`` OpenMP threads
    (per rank), on ``ranks`` MPI ranks (mpiexec for more than one)."""
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), OMP_PROC_BIND="close")
    command = [sys.executable, script, "--worker", json.dumps(config)]
    if ranks > 1:
        if shutil.which("mpiexec") is None:
            sys.exit("mpiexec not found: install openmpi-bin (maintainer/setup.sh does)")
        command = ["mpiexec", "-n", str(ranks), "--oversubscribe", "--bind-to", "core"] + \
            (["--allow-run-as-root"] if os.geteuid() == 0 else []) + command
    out = subprocess.run(command, env=env, check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def serve(worker, measure):
    """In a worker process (``worker`` is the --worker argument, or None):
    print measure(config) as JSON and return True."""
    if not worker:
        return False
    print(json.dumps(measure(json.loads(worker))))
    return True
