"""Run one benchmark configuration in a fresh Python process.

OMP_NUM_THREADS is read when the OpenMP runtime starts, so each thread count
needs its own process: the benchmark script calls itself with --worker and a
JSON configuration, and the worker prints its JSON result.
"""

import json
import os
import subprocess
import sys


def run(script, config, threads):
    """The result of ``script --worker config`` on ``threads`` OpenMP threads."""
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), OMP_PROC_BIND="close")
    out = subprocess.run([sys.executable, script, "--worker", json.dumps(config)], env=env,
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def serve(worker, measure):
    """In a worker process (``worker`` is the --worker argument, or None):
    print measure(config) as JSON and return True."""
    if not worker:
        return False
    print(json.dumps(measure(json.loads(worker))))
    return True
