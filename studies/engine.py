"""Run a study on Dask distributed: chunks of cases per task, a cache per chunk, one table.

Engine
    A :class:`distributed.LocalCluster` by default (processes, one thread each, scheduler,
    workers, nannies and the scheduler's HTTP endpoint all bound to 127.0.0.1), or an
    existing cluster given by
    its scheduler address (``tcp://HOST:8786``; ``tls://HOST:PORT`` with
    :class:`distributed.security.Security` from ``--tls-ca/--tls-cert/--tls-key``).
    Workers of an existing cluster need this checkout (same commit) on their
    ``PYTHONPATH`` and a C compiler; each task reports the code identity of its worker
    (:func:`code_identity`: generated C with ``sim/``, loop sources and flags, the Python
    that makes cases, robots, package versions), and a worker whose identity differs from
    the client's is refused, naming the worker and what differs.
Chunks and cache
    Chunk ``k`` holds cases ``[k chunk, (k + 1) chunk)``.  Its key is the sha256 of the
    study (canonical JSON), ``k``, the hash of the code identity and the table layout (the
    task's name); its result is the file ``chunk-<k>.parquet`` of the study's dataset
    folder ``<out>/<name>-<key>/`` (key: study, code identity, layout), written by atomic
    rename as soon as it is done, so an interrupted study resumes with the chunks it lacks
    and runs none twice.  At most two chunks per thread of the cluster are in flight (recounted
    after every chunk: workers that join get chunks, a worker that leaves is reported and
    its chunks rescheduled), so memory stays flat in the number of cases.  An existing
    scheduler without workers is a timeout (``--connect-timeout``) with a message.
Table
    ``build/studies/<name>-<hash>.parquet``: the chunks in case order, one row per case
    (inputs and metrics, :mod:`studies.table`), provenance in the schema metadata.
"""
from __future__ import annotations

import hashlib
import os
import pathlib
import sys
import time

from harness import batch, csim

from . import spec as S
from . import table as T

OUT = csim.ROOT / "build" / "studies"


class StudyError(RuntimeError):
    """The engine could not run the study (scheduler unreachable, worker mismatch, ...)."""


#: The Python modules whose code shapes a study's cases and results: how a study becomes
#: cases (studies/), the scenarios, the batch driver and its build, the metrics.
_PY_SOURCES = ("studies/*.py", "harness/scenarios.py", "harness/batch.py", "harness/csim.py",
               "harness/metrics.py", "harness/traction.py", "robots/*.py")
#: Packages whose versions are part of the identity.
_PACKAGES = ("numpy", "pyarrow", "mujoco", "casadi", "sympy")


def _files_hash(paths):
    h = hashlib.sha256()
    for p in sorted(set(paths)):
        h.update(str(p.relative_to(csim.ROOT)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def code_identity():
    """What decides a study's results, component by component (sha256 each):

    ``generated_c`` every file of generated_c/ (``sim/`` included: the lane kernels),
    ``loop`` the C loop and batch sources and headers of harness/c/ and the flags they are
    built with, ``python`` the modules that turn a study into cases and results
    (:data:`_PY_SOURCES`), ``robots`` the robot descriptions and their MuJoCo models,
    ``packages`` the Python version and the versions of :data:`_PACKAGES`.
    """
    from importlib import metadata
    from robots.description import ROOT as ROBOTS
    gen = csim.generated_dir()
    ident = {
        "generated_c": _files_hash(q for q in gen.rglob("*") if q.is_file()
                                   and q.suffix in (".c", ".h", ".in", ".txt", ".cmake")),
        "loop": _files_hash([*batch.BATCH_SOURCES, *batch.C_DIR.glob("*.h"),
                             *batch.C_DIR.glob("*.c")]),
        "python": _files_hash(q for pat in _PY_SOURCES for q in csim.ROOT.glob(pat)),
        "robots": _files_hash(q for q in ROBOTS.rglob("*") if q.is_file()
                              and q.suffix in (".xml", ".toml", ".urdf", ".yaml", ".json", ".stl", ".obj")),
    }
    pk = [f"python {sys.version.split()[0]}", "cflags " + " ".join(batch.CFLAGS)]
    for name in _PACKAGES:
        try:
            pk.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            pk.append(f"{name} -")
    ident["packages"] = hashlib.sha256("\n".join(pk).encode()).hexdigest()
    ident["versions"] = "; ".join(pk)
    return ident


def code_hash(ident=None):
    """One hash of :func:`code_identity` (the chunk cache key and every chunk's check)."""
    ident = ident or code_identity()
    return hashlib.sha256("|".join(f"{k}={ident[k]}" for k in sorted(ident)).encode()).hexdigest()


def identity_difference(mine, theirs):
    """The components in which two identities differ (with the versions when they do)."""
    out = [k for k in sorted(mine) if k != "versions" and mine.get(k) != theirs.get(k)]
    if "packages" in out:
        out[out.index("packages")] = f"packages ({theirs.get('versions')} vs {mine.get('versions')})"
    return out


def chunk_key(study_json, k, code):
    return hashlib.sha256(f"{study_json}|{k}|{code}|{T.FORMAT}".encode()).hexdigest()


_IDENTITY = {}


def _worker_identity():
    """The code identity of this process (computed once per process: the files do not
    change under a running worker that matters; a new worker computes its own)."""
    if not _IDENTITY:
        _IDENTITY.update(code_identity())
    return dict(_IDENTITY)


def run_chunk(study_json, k, dest=None, expect=None):
    """Worker side: chunk ``k`` of the study.

    Returns ``(table or None, code identity, pid, peak RSS [MB], "host address", info)``;
    with ``dest`` (a path every worker can write) the worker writes the chunk there itself
    and returns no table, so nothing of the results passes through the client.  ``info``:
    rows, RK4 steps and the chunk's provenance (also in the file's metadata).  With
    ``expect`` (the client's :func:`code_hash`) a worker whose code differs runs nothing
    (no build, no cases, no file) and returns only its identity, ``info = {"refused":
    True}``: the client names what differs.
    """
    import socket
    t_start = time.time()
    ident = _worker_identity()
    if expect is not None and code_hash(ident) != expect:
        try:
            from distributed import get_worker
            where = get_worker().address
        except (ImportError, ValueError):
            where = "local"
        return (None, ident, os.getpid(), _peak_rss_mb(), f"{socket.gethostname()} {where}",
                {"refused": True})
    study = S.Study.from_json(study_json)
    n = S.n_cases(study)
    lo, hi = k * study.chunk, min((k + 1) * study.chunk, n)
    inputs, arr = S.case_block(study, range(lo, hi))
    res = batch.run(arr)
    try:
        from distributed import get_worker
        where = get_worker().address
    except (ImportError, ValueError):
        where = "local"
    where = f"{socket.gethostname()} {where}"
    tab = T.chunk_table(inputs, res)
    prov = T.chunk_provenance(where, ident, t_start, time.time())
    info = {"rows": tab.num_rows, "steps": int(sum(tab.column("steps").to_pylist())),
            "provenance": prov}
    if dest is not None:
        T.write_atomic(tab, dest, prov)
        tab = None
    return tab, ident, os.getpid(), _peak_rss_mb(), where, info


def _peak_rss_mb():
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _command():
    """The command line of this process when it is ``python -m studies``, else None."""
    if sys.argv and sys.argv[0].endswith(os.path.join("studies", "__main__.py")):
        return "python -m studies " + " ".join(sys.argv[1:])
    return None


def _duration(s):
    s = int(round(s))
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


class Progress:
    """Progress bar on stderr (redrawn on a terminal, one line per 10 % otherwise)."""

    def __init__(self, total, label, stream=None, cases=None):
        self.total, self.label, self.done = max(int(total), 1), label, 0
        self.cases, self.cases_done = cases, 0
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self._last = -1
        self.t0 = time.perf_counter()
        self.stream.write(f"{self.label}: 0/{self.total} chunks submitted, waiting for the "
                          f"first\n" if not self.tty else f"{self.label:20s} starting ...")
        self.stream.flush()

    def rate(self):
        """(cases per second so far, seconds left at that rate) or (None, None)."""
        dt = time.perf_counter() - self.t0
        if not self.cases_done or dt <= 0:
            return None, None
        r = self.cases_done / dt
        left = (self.cases - self.cases_done) / r if self.cases else None
        return r, left

    def step(self, n=1, cases=0):
        self.done += n
        self.cases_done += cases
        pct = int(100 * self.done / self.total)
        r, left = self.rate()
        tail = (f", {r:.3g} cases/s" + (f", ETA {_duration(left)}" if left is not None else "")
                if r else "")
        if self.tty and pct != self._last:
            fill = pct * 30 // 100
            self.stream.write(f"\r{self.label:20s} [{'#' * fill}{'.' * (30 - fill)}] "
                              f"{self.done}/{self.total} chunks{tail}   ")
        elif not self.tty and pct // 10 != self._last // 10:
            self.stream.write(f"{self.label}: {self.done}/{self.total} chunks "
                              f"({time.perf_counter() - self.t0:.0f} s{tail})\n")
        self._last = pct
        self.stream.flush()

    def close(self):
        if self.tty:
            self.stream.write("\n")
        self.stream.flush()


def security_from(tls_ca=None, tls_cert=None, tls_key=None):
    """A Dask ``Security`` for TLS, or None (plain TCP) if no file is given."""
    files = {"--tls-ca": tls_ca, "--tls-cert": tls_cert, "--tls-key": tls_key}
    if not any(files.values()):
        return None
    missing = [k for k, v in files.items() if not v]
    if missing:
        raise StudyError(f"TLS needs all of --tls-ca, --tls-cert, --tls-key (missing {', '.join(missing)})")
    for k, v in files.items():
        if not pathlib.Path(v).is_file():
            raise StudyError(f"{k} {v}: no such file")
    from distributed.security import Security
    return Security(tls_ca_file=str(tls_ca), tls_client_cert=str(tls_cert),
                    tls_client_key=str(tls_key), require_encryption=True)


def connect(scheduler=None, workers=2, security=None, timeout=10):
    """(client, cluster or None): an existing scheduler, or a LocalCluster on 127.0.0.1."""
    from distributed import Client, LocalCluster
    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address="127.0.0.1:0", protocol="tcp",
                               worker_dashboard_address=None)
        return Client(cluster), cluster
    if security is None and str(scheduler).startswith("tls://"):
        raise StudyError(f"{scheduler}: a tls:// scheduler needs --tls-ca, --tls-cert, --tls-key")
    check_address(scheduler)
    try:
        client = Client(scheduler, security=security, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        text = f"{type(exc).__name__}: {exc} {exc.__cause__ or ''}"
        if str(scheduler).startswith("tls://") and any(
                w in text.lower() for w in ("ssl", "certificate", "handshake", "tls")):
            raise StudyError(f"the TLS handshake with {scheduler} failed: the scheduler refused "
                             f"this client's certificate, or this client does not trust the "
                             f"scheduler's (--tls-ca, --tls-cert, --tls-key): {exc}") from None
        raise StudyError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
    try:
        client.wait_for_workers(1, timeout=timeout)
    except (OSError, TimeoutError):
        client.close()
        raise StudyError(f"the Dask scheduler at {scheduler} has no worker (none joined within "
                         f"{timeout:g} s, --connect-timeout); start workers with "
                         f"`dask worker {scheduler}`") from None
    return client, None


def check_address(scheduler):
    """Refuse (:class:`spec.InvalidStudy`, exit 2) an address that is not
    ``tcp://HOST:PORT`` or ``tls://HOST:PORT``."""
    import re
    m = re.fullmatch(r"(tcp|tls)://(\[[0-9a-fA-F:]+\]|[A-Za-z0-9_.-]+):(\d{1,5})", str(scheduler))
    if not m or not 0 < int(m.group(3)) < 65536:
        raise S.InvalidStudy(f"--scheduler {scheduler!r}: expected tcp://HOST:PORT or "
                             f"tls://HOST:PORT (e.g. tcp://10.0.0.5:8786)")


def _threads(client):
    """{worker address: threads} of the cluster now."""
    try:
        return dict(client.nthreads())
    except (OSError, TimeoutError):
        return {}


def run(study, scheduler=None, workers=2, security=None, out=OUT, cache=True, log=None,
        stop_after=None, timeout=10, workers_write=None):
    """Run ``study`` (validated first); return the path of its Parquet table.

    Parameters
    ----------
    study : Study
    scheduler : str, optional
        Address of an existing scheduler; None: a LocalCluster of ``workers`` processes.
    security : distributed.security.Security, optional
    out : path
        Output folder (``build/studies``).
    cache : bool
        Reuse cached chunks (False: recompute every chunk and overwrite the cache).
    stop_after : int, optional
        Stop after this many chunks have arrived (tests of the resumption).

    Returns
    -------
    pathlib.Path
    """
    from distributed import as_completed
    log = log or (lambda m: print(m, file=sys.stderr))
    if workers_write is None:           # a LocalCluster shares this file system
        workers_write = scheduler is None
    S.validate(study)
    out = pathlib.Path(out)
    sj = study.to_json()
    batch.build()                        # compile once here; local workers find it built
    ident = code_identity()
    code = code_hash(ident)
    n = S.n_cases(study)
    nchunks = -(-n // study.chunk)
    # the output is a partitioned dataset: one Parquet file per chunk, in a folder keyed by
    # the study and the code (its files are the cache: a chunk present is a chunk done)
    dkey = hashlib.sha256(f"{sj}|{code}|{T.FORMAT}".encode()).hexdigest()[:12]
    cdir = out / f"{study.name}-{dkey}"
    cdir.mkdir(parents=True, exist_ok=True)
    files = {k: cdir / f"chunk-{k:06d}.parquet" for k in range(nchunks)}
    todo = [k for k in range(nchunks) if not (cache and files[k].is_file())]
    log(f"studies: {study.name}: {n} cases in {nchunks} chunks of {study.chunk}; "
        f"{nchunks - len(todo)} cached, {len(todo)} to run")
    t0 = time.perf_counter()
    load0 = list(os.getloadavg())
    pids = set()
    worker_rss = 0.0
    steps_run = cases_run = 0
    if todo:
        client, cluster = connect(scheduler, workers, security, timeout)
        try:
            # chunks in flight: two per thread of the cluster, followed as workers join or
            # leave (an adaptive cluster grows the window, a lost worker is reported)
            seen = _threads(client)
            window = 2 * max(1, sum(seen.values()))
            log(f"studies: {len(seen)} workers, {sum(seen.values())} threads: up to {window} "
                f"chunks in flight")
            bar = Progress(len(todo), f"study {study.name}",
                           cases=sum(min(study.chunk, n - k * study.chunk) for k in todo))
            pending = list(todo)
            futs = {}

            def submit(k):
                dest = str(files[k]) if workers_write else None
                f = client.submit(run_chunk, sj, k, dest, code,
                                  key=f"studies-{chunk_key(sj, k, code)}",
                                  pure=False, retries=2)
                futs[f.key] = k
                return f
            ac = as_completed([submit(pending.pop(0)) for _ in range(min(window, len(pending)))])
            got = 0
            for fut in ac:
                k = futs.pop(fut.key)
                try:
                    tab, wident, pid, rss, where, info = fut.result()
                except Exception as exc:
                    raise StudyError(f"chunk {k} failed: {type(exc).__name__}: {exc}") from exc
                fut.release()
                diff = identity_difference(ident, wident)
                if diff:
                    if tab is None:
                        files[k].unlink(missing_ok=True)
                    raise StudyError(f"worker {where} (pid {pid}) runs other code than this "
                                     f"client: {', '.join(diff)} differ; run every worker from "
                                     f"the same checkout (commit, generated C, robots, package "
                                     f"versions); its result for chunk {k} was not kept")
                pids.add(pid)
                worker_rss = max(worker_rss, rss)
                if tab is not None:
                    T.write_atomic(tab, files[k], info["provenance"])
                    del tab
                steps_run += info["steps"]
                cases_run += info["rows"]
                bar.step(cases=info["rows"])
                got += 1
                if stop_after is not None and got >= stop_after:
                    break
                now = _threads(client)
                for w in sorted(set(seen) - set(now)):
                    log(f"studies: worker {w} left the cluster (its chunks are rescheduled)")
                for w in sorted(set(now) - set(seen)):
                    log(f"studies: worker {w} joined ({now[w]} threads)")
                if now:
                    seen = now
                    window = 2 * max(1, sum(now.values()))
                while pending and len(futs) < window:
                    ac.add(submit(pending.pop(0)))
            bar.close()
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
        if stop_after is not None and any(not files[k].is_file() for k in range(nchunks)):
            raise StudyError(f"stopped after {stop_after} chunks (resumable)")
    wall = time.perf_counter() - t0
    missing = [k for k in range(nchunks) if not files[k].is_file()]
    if missing:
        raise StudyError(f"chunks {missing[:5]}{' ...' if len(missing) > 5 else ''} are not in "
                         f"{cdir} (the workers cannot write --out there? use a folder every "
                         f"worker sees, or leave the writing to the client)")
    path = cdir
    T.write_companion(cdir, T.provenance(study, code, n, nchunks, ident))
    log(f"studies: {study.name}: {len(todo)} chunks in {wall:.1f} s on "
        f"{'a LocalCluster' if scheduler is None else scheduler}"
        + (f" ({len(pids)} worker processes)" if pids else "")
        + (f"; peak RSS: client {_peak_rss_mb():.0f} MB, worker {worker_rss:.0f} MB"
           if pids else ""))
    run.last = {"wall_s": wall, "chunks_run": len(todo), "chunks": nchunks,
                "cases_run": cases_run, "steps_run": steps_run,
                "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                "command": _command(), "threads": sum(seen.values()) if todo and seen else None,
                "worker_processes": len(pids), "client_peak_rss_mb": _peak_rss_mb(),
                "worker_peak_rss_mb": worker_rss, "cases": n,
                "engine": "LocalCluster" if scheduler is None else str(scheduler),
                "load_average_start": load0, "load_average_end": list(os.getloadavg())}
    import json
    # every invocation is appended to the run log; .run.json keeps the last one that ran
    # chunks (a rerun from the cache does not hide the run that made the table)
    with open(path.with_suffix(".runs.jsonl"), "a") as fh:
        fh.write(json.dumps(run.last, sort_keys=True) + "\n")
    if todo:
        path.with_suffix(".run.json").write_text(json.dumps(run.last, indent=1) + "\n")
    return path
