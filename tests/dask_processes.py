"""A Dask cluster as a user starts one: a ``dask scheduler`` process and ``dask worker`` processes on 127.0.0.1, each
single-threaded and without a nanny (so that killing a worker's process ends that worker), for the cluster test and
the cluster benchmark."""

import contextlib
import shutil
import socket
import subprocess
import sys
from pathlib import Path

#: How long a cluster may take to come up on a loaded 2-core machine (its start takes seconds; a worker imports
#: pydrake only when its first point arrives).
START_TIMEOUT_S = 120.0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def DaskProcesses(workers: int = 2):
    """Starts the scheduler and ``workers`` workers (named w1, w2, ...), waits until every worker has joined, and
    yields (the scheduler's address, {name: the worker's process}); ends them all on exit."""
    import distributed

    beside = Path(sys.executable).with_name("dask")  # this environment's, where basesense is installed
    dask = str(beside) if beside.exists() else shutil.which("dask")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = [
        subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"], **quiet)
    ]
    named = {}
    try:
        for k in range(1, workers + 1):
            named[f"w{k}"] = subprocess.Popen(
                [dask, "worker", address, "--name", f"w{k}", "--nthreads", "1", "--no-nanny", "--no-dashboard"],
                **quiet,
            )
            procs.append(named[f"w{k}"])
        with distributed.Client(address, timeout=START_TIMEOUT_S) as client:
            client.wait_for_workers(workers, timeout=START_TIMEOUT_S)
        yield address, named
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.terminate()
        for p in procs:  # seen: workers that ran the design test took 30 s each over SIGTERM; 5 s, then kill
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
