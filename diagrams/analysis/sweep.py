"""Sweeps: run a scenario over a grid or a seeded random sample of its config fields.

Every point is one call of the scenario's ``run`` (``diagrams/analysis/registry.py``) in a worker
process, with its own seed (derived from the sweep seed and the point index, so a point
gives the same numbers whichever worker runs it and in whatever order). Per point the
results record: the values set, the seed, the metrics, the status (``ok``; ``unstable``
when the simulation diverged, with the signal and time; ``failed`` with the message),
the attempts, the wall time and the worker's peak memory. With ``linearize`` each point
also records the sampled linearization's spectral radius and verdict, so the simulated
verdict sits beside the linearized one.

Nothing is lost: ``OUT/sweep.json`` (the spec, the point list and package versions) is
written first; each point is appended to ``OUT/results.csv`` as one line, flushed and
synced, as soon as it finishes; ``resume=True`` skips the points already in the file
(and refuses a file written for a different sweep); a worker that dies is retried once,
then its point is recorded as failed; Ctrl-C stops the sweep between lines.

Executors: any ``concurrent.futures.Executor``; ``"serial"`` runs the points in this process, one after another;
``"local"`` is a process pool with one
worker per core (spawned processes: each imports pydrake once); ``"dask"`` connects to
a Dask scheduler (or starts a LocalCluster when no address is given).

Examples:
    >>> from basesense.diagrams.analysis.sweep import SweepSpec, RunSweep
    >>> spec = SweepSpec(scenario="single_joint", grid={"kd": [2.0, 4.0]}, base="duration: 0.1")
    >>> result = RunSweep(spec, "out/sweep_example", workers=1, progress=False)  # doctest: +SKIP
    >>> [row["status"] for row in result.rows]  # doctest: +SKIP
    ['ok', 'ok']
"""

import asyncio
import concurrent.futures as cf
import contextlib
import csv
import io
import itertools
import json
import math
import multiprocessing
import os
import platform
import resource
import signal
import socket
import sys
import threading
import time
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict, dataclass, field, replace
from importlib import metadata
from pathlib import Path

import numpy as np
import yaml
from tqdm import tqdm

from basesense.diagrams.analysis.configs import DumpConfig, LoadConfig
from basesense.diagrams.analysis.divergence import DivergenceError
from basesense.diagrams.analysis.json_output import StrictJson
from basesense.diagrams.analysis.linearize import LinearizeSampled
from basesense.diagrams.analysis.registry import GetScenario, MakeConfig
from basesense.plants.validation import ConfigError, field_prefix

#: Where a sweep can run: a process pool on this machine, a Dask cluster, or this process one point after another.
EXECUTORS = ("local", "dask", "serial")


@dataclass
class SweepExecution:
    """Where a sweep, or every sweep of a study, runs.

    Attributes:
        executor: ``local`` (a process pool on this machine), ``dask`` (a Dask cluster) or ``serial`` (this process,
            one point after another: a debugger sees every point, and a study can run inside another sweep's worker,
            which cannot start a pool of its own).
        scheduler: The Dask scheduler's address (``tcp://HOST:PORT``), with ``executor: dask``; None starts a
            LocalCluster on this machine. With a scheduler the cluster's workers run the points (``workers`` must be
            None) and every point is submitted at once: the scheduler queues them.
        workers: Worker processes of the local pool or of the LocalCluster; None: one per core.

    Examples:
        >>> SweepExecution(executor="dask", scheduler="tcp://127.0.0.1:8786").validate()
    """

    executor: str = "local"
    scheduler: str | None = None
    workers: int | None = None

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field (no connection is tried: ``CheckScheduler`` does that)."""
        if self.executor not in EXECUTORS:
            raise ConfigError(f"executor: {self.executor!r} is not one of {', '.join(EXECUTORS)}", field="executor")
        if self.scheduler is not None:
            if not isinstance(self.scheduler, str) or not self.scheduler.strip():
                raise ConfigError(f"scheduler: {self.scheduler!r} must be an address, tcp://HOST:PORT (or None)")
            if self.executor != "dask":
                raise ConfigError("scheduler: a scheduler address needs executor dask", field="scheduler")
        if self.workers is not None:
            if isinstance(self.workers, bool) or not isinstance(self.workers, int) or self.workers < 1:
                raise ConfigError(f"workers: {self.workers!r} must be an integer >= 1 (or None: one per core)")
            if self.scheduler is not None:
                raise ConfigError(
                    "workers: the scheduler's cluster has its own workers; leave workers unset with a scheduler"
                )
            if self.executor == "serial":
                raise ConfigError("workers: serial runs one point at a time in this process; leave workers unset")


#: Points a local worker runs before it is replaced by a fresh one (bounds its memory; see ``_Executor._make``).
WORKER_TASKS = 16
FIXED_COLUMNS = ("point_id", "status", "message", "wall_time_s", "seed", "attempts", "worker_peak_rss_mib")
LINEARIZATION_COLUMNS = ("lin_spectral_radius", "lin_verdict")
HEADER_FILE = "sweep.json"
RESULTS_FILE = "results.csv"


@dataclass
class SweepSpec:
    """What to sweep.

    Attributes:
        scenario: Registered scenario name (``diagrams/analysis/registry.py``).
        grid: Field path -> values; the points are the cartesian product (first key
            slowest), at most ``MAX_SWEEP_POINTS`` (100 000) of them, as for ``cases`` and ``samples``.
        random: Field path -> [low, high]: ``samples`` points drawn uniformly.
        cases: An explicit list of points, each {field path: value} (same keys in all).
        samples: Number of random points (with ``random``).
        seed: Seeds the random draw and every point's own seed.
        base: YAML of the config every point starts from, on the scenario's defaults (the minimal
            diff ``configs.DumpConfig(config)``; empty: the defaults).
        linearize: Also record the sampled linearization's verdict per point.
        common_seed: Every point takes ``seed`` itself (common random numbers: the points differ only in the
            swept fields, the usual choice when comparing gains, and a scenario can reuse one build for all of
            them); False (the default): each point its own seed drawn from ``seed`` and its id.
    """

    scenario: str
    grid: dict = field(default_factory=dict)
    random: dict = field(default_factory=dict)
    cases: list = field(default_factory=list)
    samples: int = 0
    seed: int = 0
    base: str = ""
    linearize: bool = False
    common_seed: bool = False

    def point_seed(self, point_id: int) -> int:
        """The seed point ``point_id`` runs with (``common_seed``: ``seed``; else ``PointSeed``)."""
        return int(self.seed) if self.common_seed else PointSeed(self.seed, point_id)

    def validate(self) -> None:
        """Raises ConfigError naming what is wrong (and checks every point's config)."""
        spec = GetScenario(self.scenario)
        if not isinstance(self.base, str):
            raise ConfigError(f"base: expected YAML text (configs.DumpConfig(config)), got {type(self.base).__name__}")
        if sum(map(bool, (self.grid, self.random, self.cases))) != 1:
            raise ConfigError("sweep: give either a grid or a random sample (not both, not neither)")
        if self.cases and any(set(c) != set(self.cases[0]) for c in self.cases):
            raise ConfigError("cases: every case must set the same fields")
        for key, values in self.grid.items():
            if not isinstance(values, list) or not values:
                raise ConfigError(f"grid {key}: needs a non-empty list of values")
        count = len(self.cases) if self.cases else math.prod(map(len, self.grid.values())) if self.grid else 0
        if max(count, self.samples if isinstance(self.samples, int) else 0) > MAX_SWEEP_POINTS:
            raise ConfigError(
                f"sweep: {max(count, self.samples):,} points; a sweep takes at most {MAX_SWEEP_POINTS:,} (split it)"
            )
        if self.random:
            if not isinstance(self.samples, int) or self.samples < 1:
                raise ConfigError(f"samples: need a positive number of random points, got {self.samples}")
            for key, bounds in self.random.items():
                if len(bounds) != 2 or not np.all(np.isfinite(bounds)) or not bounds[0] < bounds[1]:
                    raise ConfigError(f"random {key}: needs finite [low, high] with low < high, got {bounds}")
        for values in self.points():
            MakeConfig(spec, self.base, values)

    def keys(self) -> list[str]:
        """The swept field paths, in column order."""
        return list(self.grid or self.random or (self.cases[0] if self.cases else {}))

    def points(self) -> list[dict]:
        """Every point as {field path: value}, in point-id order."""
        if self.cases:
            return [dict(c) for c in self.cases]
        if self.grid:
            keys = list(self.grid)
            return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*self.grid.values())]
        rng = np.random.default_rng(self.seed)
        keys = list(self.random)
        lows = np.array([self.random[k][0] for k in keys], dtype=float)
        highs = np.array([self.random[k][1] for k in keys], dtype=float)
        draws = rng.uniform(lows, highs, size=(self.samples, len(keys)))
        return [{k: float(v) for k, v in zip(keys, row, strict=True)} for row in draws]


def PointSeed(sweep_seed: int, point_id: int) -> int:
    """The seed of one point: independent of worker and order."""
    return int(np.random.SeedSequence([int(sweep_seed), int(point_id)]).generate_state(1)[0])


#: The most points a sweep accepts: each is a simulation of a tenth of a second to minutes, so 100 000 points are
#: hours to days of a cluster's time; a grid beyond it is a typing error more often than a plan.
MAX_SWEEP_POINTS = 100_000


def ParseGridArgument(text: str) -> tuple[str, list]:
    """``key=start:stop:n`` (n values, ends included) or ``key=v1,v2,...`` -> (key, values)."""
    if "=" not in text:
        raise ConfigError(f"--grid {text}: expected key=start:stop:n or key=v1,v2,...")
    key, rhs = text.split("=", 1)
    try:
        if ":" not in rhs:
            return key, [yaml.safe_load(v) for v in rhs.split(",")]
        start, stop, n = rhs.split(":")
        start, stop, n = float(start), float(stop), int(n)
        if n < 1:
            raise ValueError
    except (ValueError, yaml.YAMLError):
        raise ConfigError(f"--grid {text}: expected key=start:stop:n (n >= 1) or key=v1,v2,...") from None
    if n > MAX_SWEEP_POINTS:
        raise ConfigError(f"--grid {text}: {n:,} values; a sweep takes at most {MAX_SWEEP_POINTS:,} points")
    return key, [float(v) for v in np.linspace(start, stop, n)]


def ParseRangeArgument(text: str) -> tuple[str, list[float]]:
    """``key=low:high`` -> (key, [low, high])."""
    try:
        key, rhs = text.split("=", 1)
        low, high = (float(v) for v in rhs.split(":"))
    except ValueError:
        raise ConfigError(f"--range {text}: expected key=low:high") from None
    return key, [low, high]


def _peak_rss_mib() -> float:
    """This process's peak resident memory [MiB]: Linux's VmHWM, which starts afresh at exec (a spawned worker's
    getrusage maximum still holds its forking parent's size, e.g. a large test process's), else ru_maxrss."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return float(line.split()[1]) / 1024.0  # kB
    except OSError:
        pass
    try:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    except OSError:
        return float("nan")


def RunPoint(scenario: str, base: str, values: dict, seed: int, *, linearize: bool = False) -> dict:
    """Runs one point (in a worker): status, message, metrics, linearized verdict, time, memory."""
    t0 = time.perf_counter()
    out = {"status": "ok", "message": "", "metrics": {}}
    try:
        spec = GetScenario(scenario)
        config = MakeConfig(spec, base, values, seed=seed)
        out["metrics"] = {k: float(v) for k, v in spec.run(config).items()}
    except DivergenceError as e:
        out["status"], out["message"] = "unstable", str(e)
    except Exception as e:  # a point that fails is a result, not a crash of the sweep
        out["status"], out["message"] = "failed", f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}"
    if linearize and out["status"] != "failed":
        out.update(_linearized_verdict(scenario, base, values, seed))
    out["wall_time_s"] = time.perf_counter() - t0
    out["worker_peak_rss_mib"] = _peak_rss_mib()
    return out


def _linearized_verdict(scenario, base, values, seed) -> dict:
    try:
        spec = GetScenario(scenario)
        config = MakeConfig(spec, base, values, seed=seed)
        diagram, context = spec.operating_point(config, False)
        st = LinearizeSampled(diagram, context, [], [], units=spec.units).stability()
        return {"lin_spectral_radius": st["spectral_radius"], "lin_verdict": st["verdict"]}
    except Exception as e:
        return {"lin_spectral_radius": float("nan"), "lin_verdict": f"error: {type(e).__name__}: {e}"}


@dataclass
class SweepResult:
    """Rows (one dict per point, in point-id order), the header and a summary."""

    rows: list
    header: dict
    summary: dict


def _versions() -> dict:
    out = {"python": platform.python_version()}
    for name in ("basesense", "drake", "numpy", "scipy", "dask", "distributed"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return out


def _columns(spec: SweepSpec) -> list[str]:
    metrics = list(GetScenario(spec.scenario).metrics)
    return list(FIXED_COLUMNS) + spec.keys() + metrics + (list(LINEARIZATION_COLUMNS) if spec.linearize else [])


def _format_row(columns, pid, values, seed, attempts, result) -> dict:
    row = {c: "" for c in columns}
    row.update(
        point_id=pid,
        status=result["status"],
        message=result["message"],
        wall_time_s=repr(float(result.get("wall_time_s", float("nan")))),
        seed=seed,
        attempts=attempts,
        worker_peak_rss_mib=repr(float(result.get("worker_peak_rss_mib", float("nan")))),
    )
    for k, v in values.items():
        row[k] = json.dumps(v)
    for k, v in result.get("metrics", {}).items():
        if k in row:
            row[k] = repr(float(v))
    for k in LINEARIZATION_COLUMNS:
        if k in result and k in row:
            row[k] = repr(float(result[k])) if k == "lin_spectral_radius" else result[k]
    return row


def _parse_row(header, raw: dict) -> dict:
    keys, metrics = header["keys"], header["metrics"]
    row = {
        "point_id": int(raw["point_id"]),
        "status": raw["status"],
        "message": raw["message"],
        "wall_time_s": float(raw["wall_time_s"]),
        "seed": int(raw["seed"]),
        "attempts": int(raw["attempts"]),
        "worker_peak_rss_mib": float(raw["worker_peak_rss_mib"]),
    }
    for k in keys:
        row[k] = json.loads(raw[k])
    for k in metrics:
        row[k] = float(raw[k]) if raw.get(k, "") != "" else float("nan")
    if "lin_verdict" in raw:
        row["lin_spectral_radius"] = float(raw["lin_spectral_radius"]) if raw["lin_spectral_radius"] else float("nan")
        row["lin_verdict"] = raw["lin_verdict"]
    return row


def LoadSweep(out) -> SweepResult:
    """Reads ``OUT/sweep.json`` and ``OUT/results.csv`` (rows sorted by point id)."""
    out = Path(out)
    header_path = out / HEADER_FILE
    if not header_path.is_file():
        raise ConfigError(f"{header_path}: no sweep header here")
    try:
        header = json.loads(header_path.read_text())
    except json.JSONDecodeError as e:
        raise ConfigError(f"{header_path}: not a sweep header (corrupt JSON at line {e.lineno}: {e.msg})") from None
    if not isinstance(header, dict) or not {"keys", "metrics", "n_points"} <= set(header):
        raise ConfigError(f"{header_path}: not a sweep header (no keys, metrics or n_points)")
    rows = []
    path = out / RESULTS_FILE
    if path.is_file():
        text = path.read_text()
        if text and not text.endswith("\n"):
            text = text[: text.rfind("\n") + 1]  # a line cut by a kill is not a result
        for line, raw in enumerate(csv.DictReader(io.StringIO(text)), start=2):
            try:
                rows.append(_parse_row(header, raw))
            except (KeyError, TypeError, ValueError, AttributeError) as e:
                raise ConfigError(
                    f"{path}: line {line} is not a row of this sweep ({type(e).__name__}: {e}); "
                    "repair or remove the line, then --resume reruns its point"
                ) from None
    rows.sort(key=lambda r: r["point_id"])
    return SweepResult(rows, header, _summary(rows, header, None))


def _summary(rows, header, elapsed) -> dict:
    counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", "unstable", "failed")}
    out = {"points": header["n_points"], "recorded": len(rows), **counts}
    if rows:
        out["worker_peak_rss_mib_max"] = float(np.nanmax([r["worker_peak_rss_mib"] for r in rows]))
        out["mean_point_wall_time_s"] = float(np.mean([r["wall_time_s"] for r in rows]))
    if elapsed:
        out["elapsed_s"] = elapsed
    return out


def _WorkerInit(parent_pid: int) -> None:
    """Each local worker: Ctrl-C is the parent's to handle (the terminal sends SIGINT to the whole process group;
    the parent ends the workers), and a worker whose parent is gone (killed with SIGKILL, say) exits within a
    second instead of living on as an orphan."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch() -> None:
        while True:
            time.sleep(0.5)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


class _Executor:
    """Owns (or borrows) the executor and rebuilds a broken local pool."""

    def __init__(self, executor, workers, scheduler):
        self._kind = executor if isinstance(executor, str) else "given"
        self._given = None if isinstance(executor, str) else executor
        self.workers = workers or os.cpu_count() or 1
        self._scheduler = scheduler
        self._client = self._cluster = None
        if self._kind not in (*EXECUTORS, "given"):
            raise ConfigError(f"executor: '{executor}' is not one of {', '.join(EXECUTORS)}")
        self.pool = self._make()

    @property
    def in_flight(self) -> float:
        """Points submitted at a time: one a worker for the local pool (the rest wait in the queue, so a point that
        kills its worker is known); every point for Dask or a given executor, which queue them (a cluster of many
        workers then has work)."""
        return {"local": self.workers, "serial": 1}.get(self._kind, math.inf)

    def _make(self):
        if self._kind == "given":
            return self._given
        if self._kind == "serial":  # one thread beside this one: the points run here, in turn
            return cf.ThreadPoolExecutor(max_workers=1, thread_name_prefix="serial-point")
        if self._kind == "local":
            # Workers restart after WORKER_TASKS points: a built diagram is not freed when it goes out of scope
            # (Python systems that keep the plant they read form a cycle through C++ ownership that Python's
            # collector cannot see; ~90 MB per insertion diagram), so a long sweep in one worker grew to 11 GB
            # by 120 cycles and swapped the machine.
            return cf.ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=multiprocessing.get_context("spawn"),
                max_tasks_per_child=WORKER_TASKS,
                initializer=_WorkerInit,
                initargs=(os.getpid(),),
            )
        try:  # lazy: Dask is an optional dependency (the dask extra)
            from distributed import Client, LocalCluster
        except ImportError:
            raise ConfigError("--executor dask needs Dask distributed: pip install 'basesense[dask]'") from None
        if self._client is None:
            if self._scheduler:
                self._client = Client(self._scheduler)
            else:
                self._cluster = LocalCluster(
                    n_workers=self.workers, threads_per_worker=1, processes=True, dashboard_address=None
                )
                self._client = Client(self._cluster)
        return self._client.get_executor()

    def rebuild(self):
        if self._kind == "local":
            self.pool.shutdown(wait=False, cancel_futures=True)
            self.pool = self._make()

    def close(self, cancel: bool = False):
        if self._kind == "serial":
            self.pool.shutdown(wait=not cancel, cancel_futures=cancel)
        if self._kind == "local":
            # The worker processes, taken before shutdown (which drops the pool's table of them).
            processes = list((getattr(self.pool, "_processes", None) or {}).values())
            self.pool.shutdown(wait=not cancel, cancel_futures=cancel)
            if cancel:
                for p in processes:
                    p.terminate()
                for p in processes:
                    p.join(timeout=5.0)
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()


#: The file that says which study a folder holds (its registered name), so that ``--resume`` continues only that.
STUDY_MARKER = ".basesense-study"


def ClaimStudyFolder(out, study: str, resume: bool, *, write: bool = True) -> None:
    """Checks that folder ``out`` may take study ``study``'s run, then (``write``) marks it as that study's.

    With ``resume`` the folder must hold a run of the same study (its ``STUDY_MARKER``); without, it must not hold
    another study's. A folder with other files and no marker is no study's run to resume.

    Raises:
        ConfigError: naming ``--resume`` or ``--out``.
    """
    out = Path(out)
    marker = out / STUDY_MARKER
    held = marker.read_text().strip() if marker.is_file() else None
    if resume and held is None:
        raise ConfigError(f"--resume: {out} holds no {study} run to continue (no {STUDY_MARKER} in it)")
    if held is not None and held != study:
        raise ConfigError(f"--out: {out} holds a run of {held}, not of {study}; choose another --out")
    if write:
        out.mkdir(parents=True, exist_ok=True)
        marker.write_text(study + "\n")


def CheckScheduler(address: str, timeout: float = 5.0, *, field: str = "--scheduler") -> None:
    """Refuses a Dask scheduler ``address`` (``tcp://host:port``, ``host:port`` or ``host``; port 8786 by default)
    that does not answer as one within ``timeout`` [s], before anything is written (Dask's own client waits 30 s and
    then fails mid-run): a TCP connection first (refused or silent: at once), then Dask's handshake (something else
    listening there).

    Raises:
        ConfigError: naming ``field`` (the option or config field that gave the address) and the reason.
    """
    rest = address.split("://", 1)[-1].rstrip("/")
    host, _, port = rest.rpartition(":") if ":" in rest else (rest, "", "8786")
    try:
        socket.create_connection((host.strip("[]") or "localhost", int(port)), timeout=timeout).close()
    except ValueError:
        raise ConfigError(f"{field}: {address}: expected tcp://HOST:PORT", field=field) from None
    except OSError as e:
        reason = "no answer" if isinstance(e, TimeoutError) else (e.strerror or str(e))
        raise ConfigError(
            f"{field}: {address}: no Dask scheduler there ({reason} within {timeout:g} s)", field=field
        ) from None
    from distributed.comm import connect

    async def handshake():
        comm = await connect(address, timeout=timeout)
        await comm.close()

    try:  # in a thread of its own: asyncio.run refuses a running event loop (a notebook's)
        with cf.ThreadPoolExecutor(1) as pool:
            pool.submit(asyncio.run, handshake()).result()
    except Exception as e:  # a timeout, a refused handshake, or garbage read as a message
        raise ConfigError(
            f"{field}: {address}: something answers there, but not a Dask scheduler ({type(e).__name__})", field=field
        ) from None


@contextlib.contextmanager
def StudyExecutor(execution: SweepExecution, *, field: str = "execution"):
    """One executor for every sweep of a study (its rounds, its sources), as a context manager.

    Yields what ``RunSweep``'s ``executor`` takes: ``"local"`` (each sweep its own process pool on this machine),
    ``"serial"`` (each sweep in this process, a point at a time), or the executor of one Dask client, connected to
    ``execution.scheduler`` (checked first, within seconds: see ``CheckScheduler``) or to a LocalCluster of
    ``execution.workers`` processes, closed on exit. A Dask worker that dies mid-study loses nothing: the scheduler
    runs its points again on the others, with the same seeds.

    Args:
        execution: Where the study runs (validated here).
        field: The config field that holds ``execution``, named in errors (``execution.scheduler: ...``).

    Raises:
        ConfigError: a bad ``execution``, or a scheduler that does not answer.

    Examples:
        >>> with StudyExecutor(SweepExecution()) as executor:
        ...     executor
        'local'
    """
    with field_prefix(f"{field}."):
        execution.validate()
        if execution.scheduler is not None:
            CheckScheduler(execution.scheduler, field="scheduler")
    if execution.executor in ("local", "serial"):
        yield execution.executor
        return
    ex = _Executor("dask", execution.workers, execution.scheduler)
    try:
        yield ex.pool
    finally:
        ex.close()


def RunConcurrently(jobs: dict, executor, done=None) -> dict:
    """Runs a study's independent parts, ``jobs`` ({name: a callable of no arguments whose sweeps run on
    ``executor``}), and returns {name: its result} in the jobs' order.

    On the local and serial executors one after another (each sweep has a process pool of every core, or this
    process); on a Dask one all at
    once, each in a thread of its own, so that the cluster holds every part's points at once (the parts of a
    bisection wait on each other; different sources, axes or factors need not). ``done(name, result)`` is told
    each as it ends. The first part that raises stops the rest from starting and is raised.

    Examples:
        >>> RunConcurrently({"a": lambda: 1, "b": lambda: 2}, "local")
        {'a': 1, 'b': 2}
    """
    results = {}
    if executor in ("local", "serial"):
        for name, job in jobs.items():
            results[name] = job()
            if done is not None:
                done(name, results[name])
        return results
    pool = cf.ThreadPoolExecutor(max(1, len(jobs)), thread_name_prefix="study")
    try:
        futures = {pool.submit(job): name for name, job in jobs.items()}
        for fut in cf.as_completed(futures):
            results[futures[fut]] = fut.result()
            if done is not None:
                done(futures[fut], results[futures[fut]])
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()
    return {name: results[name] for name in jobs}


def RunSweep(
    spec: SweepSpec,
    out,
    executor="local",
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
) -> SweepResult:
    """Runs (or resumes) a sweep, streaming each point to ``OUT/results.csv``.

    Args:
        spec: What to sweep; validated here (every point's config too).
        out: Output directory.
        executor: "local" (process pool), "dask", "serial" (this process), or any concurrent.futures.Executor.
        workers: Worker processes of the local pool or the LocalCluster (default: one per core); unused with a
            given executor (``StudyExecutor`` made it with its workers).
        scheduler: Dask scheduler address (``executor="dask"``); none starts a LocalCluster.
        resume: Continue the sweep recorded in ``out`` (same spec), skipping its points.
        progress: Show a progress bar with ETA (tqdm) on stderr.

    Returns:
        SweepResult with every recorded point.

    Raises:
        ConfigError: a bad spec, an existing sweep without ``resume``, or a resume of a
            different sweep.
        KeyboardInterrupt: after Ctrl-C; the file then holds every finished point.
    """
    spec.validate()
    if isinstance(executor, str):
        SweepExecution(executor, scheduler, workers).validate()
        if scheduler is not None:
            CheckScheduler(scheduler, field="scheduler")
    elif workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ConfigError(f"workers: {workers!r} must be an integer >= 1 (or None: one per core)")
    # The base in its canonical form (what differs from the defaults), so the same sweep is recognized on
    # --resume however its YAML was written.
    spec = replace(spec, base=DumpConfig(LoadConfig(GetScenario(spec.scenario).config_type, spec.base)))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    points = spec.points()
    columns = _columns(spec)
    header = {
        "spec": asdict(spec),
        "keys": spec.keys(),
        "metrics": list(GetScenario(spec.scenario).metrics),
        "columns": columns,
        "n_points": len(points),
        "points": points,
        "versions": _versions(),
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    header_path, results_path = out / HEADER_FILE, out / RESULTS_FILE
    done = set()
    if header_path.exists():
        if not resume:
            raise ConfigError(f"{out}: a sweep is already recorded here; pass --resume or choose another --out")
        old = json.loads(header_path.read_text())
        if old.get("spec") != header["spec"] or old.get("points") != points:
            raise ConfigError(f"--resume: {header_path} was written for a different sweep")
        header = old
        done = {r["point_id"] for r in LoadSweep(out).rows}
        _truncate_partial_line(results_path)
    else:
        header_path.write_text(json.dumps(header, indent=1))
    if not results_path.exists() or results_path.stat().st_size == 0:
        with open(results_path, "w", newline="") as f:
            csv.writer(f).writerow(columns)
    todo = [i for i in range(len(points)) if i not in done]
    t_start = time.perf_counter()
    if todo:
        _run_points(spec, points, todo, columns, results_path, executor, workers, scheduler, progress, len(done))
    result = LoadSweep(out)
    result.summary = _summary(result.rows, result.header, time.perf_counter() - t_start)
    (out / "summary.json").write_text(StrictJson(result.summary, indent=1))
    return result


def _truncate_partial_line(path: Path) -> None:
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with open(path, "r+b") as f:
            f.truncate(data.rfind(b"\n") + 1)


def _run_points(spec, points, todo, columns, results_path, executor, workers, scheduler, progress, n_done):
    ex = _Executor(executor, workers, scheduler)
    attempts = {pid: 0 for pid in todo}
    queue = list(todo)
    pending: dict = {}
    bar = tqdm(
        total=len(points),
        initial=n_done,
        unit="pt",
        desc=f"sweep {spec.scenario}",
        disable=not progress,
        file=sys.stderr,
        dynamic_ncols=True,
    )
    f = open(results_path, "a", newline="")
    writer_buf = io.StringIO()
    writer = csv.DictWriter(writer_buf, fieldnames=columns)

    def write(row):
        writer_buf.seek(0)
        writer_buf.truncate()
        writer.writerow(row)
        f.write(writer_buf.getvalue())  # one whole line per point
        f.flush()
        os.fsync(f.fileno())
        bar.update(1)

    def submit(pid):
        seed = spec.point_seed(pid)
        try:
            fut = ex.pool.submit(RunPoint, spec.scenario, spec.base, points[pid], seed, linearize=spec.linearize)
        except BrokenProcessPool:
            # A worker died after the last result was read (the pool breaks between wait and submit under
            # load): this point never ran, so it uses no attempt; the ones in flight do, as below.
            rebuild_broken_pool()
            fut = ex.pool.submit(RunPoint, spec.scenario, spec.base, points[pid], seed, linearize=spec.linearize)
        attempts[pid] += 1
        pending[fut] = pid

    retries: list = []  # points whose worker died: rerun one at a time, so a crash names its point

    def requeue_or_fail(pid, message):
        if attempts[pid] < 2:
            retries.append(pid)
        else:
            write(
                _format_row(
                    columns,
                    pid,
                    points[pid],
                    spec.point_seed(pid),
                    attempts[pid],
                    {"status": "failed", "message": message},
                )
            )

    def rebuild_broken_pool():
        for fut, pid in pending.items():
            if fut.done() and not fut.cancelled() and fut.exception() is None:  # finished before the break
                write(_format_row(columns, pid, points[pid], spec.point_seed(pid), attempts[pid], fut.result()))
            else:  # every other future of a broken pool fails; each used an attempt
                requeue_or_fail(pid, "worker died twice")
        pending.clear()
        ex.rebuild()

    interrupted = False
    try:
        while queue or pending or retries:
            if retries:
                if not pending:
                    submit(retries.pop(0))
            else:
                while queue and len(pending) < ex.in_flight:
                    submit(queue.pop(0))
            finished, _ = cf.wait(list(pending), timeout=1.0, return_when=cf.FIRST_COMPLETED)
            broken = False
            for fut in finished:
                pid = pending.pop(fut)
                try:
                    result = fut.result()
                except Exception as e:  # the worker died (or the executor failed), not the point
                    broken = broken or isinstance(e, BrokenProcessPool)
                    requeue_or_fail(pid, f"worker died twice: {type(e).__name__}: {e}")
                    continue
                write(_format_row(columns, pid, points[pid], spec.point_seed(pid), attempts[pid], result))
            if broken:
                rebuild_broken_pool()
    except KeyboardInterrupt:
        interrupted = True
        raise
    finally:
        bar.close()
        f.close()
        ex.close(cancel=interrupted)
