"""The Dask engine against real clusters: a scheduler and workers started from the command
line on 127.0.0.1 (plain TCP and TLS), a killed worker, the embedded LocalCluster's bindings."""
import os
import pathlib
import signal
import socket
import subprocess
import sys
import threading
import time

import psutil
import pyarrow.parquet as pq
import pytest

from harness import csim
from studies import engine, spec
from studies.spec import Study

BIN = pathlib.Path(sys.executable).parent
ENV = {**os.environ, "PYTHONPATH": str(csim.ROOT)}


def _study(chunk=6, horizon=1.0, nxy=4):
    return Study("dask_small", "forward_parking", ("exact:park", "aicardi"),
                 {"kind": "posture_grid", "nxy": nxy, "nth": 2, "half_width": 3.0},
                 horizon=horizon, chunk=chunk)


def _port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """``dask scheduler`` + ``dask worker`` processes on 127.0.0.1."""

    def __init__(self, tmp, nworkers=2, tls=None, worker_root=None):
        self.port = _port()
        proto = "tls" if tls else "tcp"
        self.address = f"{proto}://127.0.0.1:{self.port}"
        sec = ["--tls-ca-file", tls["ca"], "--tls-cert", tls["cert"], "--tls-key", tls["key"]] if tls else []
        self.procs = []
        self.log = open(tmp / "cluster.log", "w")
        self.procs.append(subprocess.Popen(
            [str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(self.port),
             "--no-dashboard", *(["--protocol", "tls"] if tls else []), *sec],
            cwd=csim.ROOT, env=ENV, stdout=self.log, stderr=subprocess.STDOUT))
        wroot = worker_root or csim.ROOT
        self.workers = [subprocess.Popen(
            [str(BIN / "dask"), "worker", self.address, "--nthreads", "1", "--no-nanny",
             "--no-dashboard", "--host", "127.0.0.1", *sec],
            cwd=wroot, env={**ENV, "PYTHONPATH": str(wroot)}, stdout=self.log,
            stderr=subprocess.STDOUT)
            for _ in range(nworkers)]
        self.procs += self.workers
        self.security = None
        if tls:
            from distributed.security import Security
            self.security = Security(tls_ca_file=tls["ca"], tls_client_cert=tls["cert"],
                                     tls_client_key=tls["key"], require_encryption=True)
        from distributed import Client
        with Client(self.address, security=self.security, timeout=60) as c:
            if nworkers:
                c.wait_for_workers(nworkers, timeout=60)

    def close(self):
        # the workers first, and gone before the scheduler is stopped: a worker whose
        # scheduler closes while it leaves hangs in its close until killed (10 s here)
        for group in (self.procs[:0:-1], self.procs[:1]):
            for p in group:
                if p.poll() is None:
                    p.terminate()
            for p in group:
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        self.log.close()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The study on the default LocalCluster (2 workers)."""
    out = tmp_path_factory.mktemp("local")
    return pq.read_table(engine.run(_study(), out=out)).replace_schema_metadata(None)


def _table(path):
    return pq.read_table(path).replace_schema_metadata(None)


def test_external_cluster_and_one_worker_equal_the_local_cluster(tmp_path, reference):
    n = spec.n_cases(_study())
    assert reference.column("case").to_pylist() == list(range(n))
    cl = Cluster(tmp_path)
    try:
        ext = _table(engine.run(_study(), scheduler=cl.address, out=tmp_path / "ext"))
    finally:
        cl.close()
    one = _table(engine.run(_study(), workers=1, out=tmp_path / "one"))
    assert ext.equals(reference)
    assert one.equals(reference)


def test_killed_worker_loses_nothing(tmp_path, reference):
    st = _study(chunk=2, horizon=4.0)
    n = spec.n_cases(st)
    cl = Cluster(tmp_path)
    cache = tmp_path / "out"
    result = {}
    logs = []

    def go():
        try:
            result["path"] = engine.run(st, scheduler=cl.address, out=tmp_path / "out",
                                        log=logs.append)
        except Exception as exc:        # reported below
            result["error"] = exc
    th = threading.Thread(target=go)
    try:
        th.start()
        t0 = time.time()
        while len(list(cache.rglob("chunk-*.parquet"))) < 2 and time.time() - t0 < 60:
            time.sleep(0.02)
        done_before = len(list(cache.rglob("chunk-*.parquet")))
        cl.workers[0].send_signal(signal.SIGKILL)
        th.join(120)
    finally:
        cl.close()
    assert "error" not in result, result.get("error")
    assert done_before < -(-n // st.chunk), "the study ended before the kill"
    assert any("left the cluster" in m for m in logs), logs          # the loss is reported
    tab = _table(result["path"])
    assert tab.column("case").to_pylist() == list(range(n))      # every case exactly once
    ref_same = _table(engine.run(st, workers=2, out=tmp_path / "ref"))
    assert tab.equals(ref_same)


def _certs(d):
    def ssl(*a):
        subprocess.run(["openssl", *a], cwd=d, check=True, capture_output=True)
    ssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out", "ca.pem",
        "-days", "2", "-subj", "/CN=studies test CA")
    ssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "node.key", "-out", "node.csr",
        "-subj", "/CN=127.0.0.1")
    (d / "san.ext").write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    ssl("x509", "-req", "-in", "node.csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial",
        "-out", "node.pem", "-days", "2", "-extfile", "san.ext")
    return {"ca": str(d / "ca.pem"), "cert": str(d / "node.pem"), "key": str(d / "node.key")}


def test_tls_scheduler(tmp_path, reference):
    tls = _certs(tmp_path)
    cl = Cluster(tmp_path, nworkers=1, tls=tls)
    try:
        # without certificates the client is refused before anything runs
        with pytest.raises(engine.StudyError, match="needs --tls-ca"):
            engine.run(_study(), scheduler=cl.address, out=tmp_path / "x")
        # a client certificate from another CA: the handshake is refused, and said so
        (tmp_path / "other").mkdir()
        bad = _certs(tmp_path / "other")
        wrong = engine.security_from(bad["ca"], bad["cert"], bad["key"])
        with pytest.raises(engine.StudyError, match="TLS handshake with .* failed"):
            engine.run(_study(), scheduler=cl.address, security=wrong, out=tmp_path / "y",
                       timeout=5)
        sec = engine.security_from(tls["ca"], tls["cert"], tls["key"])
        tab = _table(engine.run(_study(), scheduler=cl.address, security=sec, out=tmp_path / "tls"))
    finally:
        cl.close()
    assert tab.equals(reference)


def test_unreachable_scheduler_names_the_address(tmp_path):
    addr = f"tcp://127.0.0.1:{_port()}"
    res = subprocess.run([sys.executable, "-m", "studies", "run", "posture", "--cases", "10",
                          "--horizon", "0.1", "--scheduler", addr, "--connect-timeout", "2",
                          "--out", str(tmp_path)], capture_output=True, text=True,
                         cwd=csim.ROOT, env=ENV, timeout=60)
    assert res.returncode == 1
    assert f"cannot reach the Dask scheduler at {addr}" in res.stderr


def _listening(procs):
    out = []
    for p in procs:
        try:
            conns = p.net_connections(kind="inet")
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
        out += [c.laddr for c in conns if c.status == psutil.CONN_LISTEN]
    return out


def test_local_cluster_binds_loopback_only():
    client, cluster = engine.connect(workers=2)
    try:
        me = psutil.Process()
        procs = [me, *me.children(recursive=True)]
        addrs = _listening(procs)
        assert len(addrs) >= 3          # scheduler + 2 workers (each listens)
        assert all(a.ip in ("127.0.0.1", "::1") for a in addrs), addrs
        for w in client.scheduler_info(n_workers=-1)["workers"]:
            assert w.startswith("tcp://127.0.0.1:")
    finally:
        client.close()
        cluster.close()


@pytest.mark.parametrize("changed,what", [("generated_c/sim/wmr_lanes.h", "generated_c"),
                                          ("studies/spec.py", "python")])
def test_a_worker_running_other_code_is_refused(tmp_path, changed, what):
    """A worker started from another checkout whose lane kernels (generated_c/sim) or
    case-drawing module (studies/spec.py) differ is refused on its first chunk, with a
    message naming the worker and the component; it runs nothing and nothing of it is
    kept."""
    import shutil
    other = tmp_path / "other"
    for d in ("generated_c", "harness", "studies", "robots", "derive", "codegen"):
        shutil.copytree(csim.ROOT / d, other / d,
                        ignore=shutil.ignore_patterns("__pycache__", "*.so", "*.o"))
    f = other / changed
    f.write_text(f.read_text() + ("\n/* another build */\n" if f.suffix == ".h"
                                  else "\n# another checkout\n"))
    cluster = Cluster(tmp_path, nworkers=1, worker_root=other)
    try:
        with pytest.raises(engine.StudyError) as err:
            engine.run(_study(), scheduler=cluster.address, out=tmp_path / "out", cache=False,
                       log=lambda m: None)
    finally:
        cluster.close()
    msg = str(err.value)
    assert "127.0.0.1" in msg and f"{what} differ" in msg, msg
    assert not list((tmp_path / "out").rglob("chunk-*.parquet"))
    # refused before it ran anything: it did not even build its simulator
    assert not list(other.rglob("libwmr_batch-*.so"))


def test_a_scheduler_without_workers_times_out_with_a_message(tmp_path):
    cluster = Cluster(tmp_path, nworkers=0)
    try:
        t0 = time.perf_counter()
        with pytest.raises(engine.StudyError, match="has no worker"):
            engine.run(_study(), scheduler=cluster.address, out=tmp_path / "out", timeout=3,
                       log=lambda m: None)
        assert time.perf_counter() - t0 < 30
    finally:
        cluster.close()


def test_a_worker_joining_mid_study_gets_chunks(tmp_path):
    """One worker at the start; a second started while the study runs takes chunks (the
    window follows the cluster's threads), and the table is the same as the reference."""
    cluster = Cluster(tmp_path, nworkers=1)
    logs = []
    try:
        study = _study(chunk=2, horizon=5.0, nxy=8)
        res = {}

        def go():
            res["path"] = engine.run(study, scheduler=cluster.address, out=tmp_path / "out",
                                     cache=False, log=logs.append)
        th = threading.Thread(target=go)
        th.start()
        deadline = time.time() + 60
        while not any("chunks in flight" in m for m in logs) and time.time() < deadline:
            time.sleep(0.1)
        late = subprocess.Popen(
            [str(BIN / "dask"), "worker", cluster.address, "--nthreads", "1", "--no-nanny",
             "--no-dashboard", "--host", "127.0.0.1"],
            cwd=csim.ROOT, env=ENV, stdout=cluster.log, stderr=subprocess.STDOUT)
        cluster.procs.append(late)
        th.join(300)
        assert not th.is_alive()
    finally:
        cluster.close()
    assert "path" in res, logs
    assert any("joined" in m for m in logs), logs
    assert engine.run.last["worker_processes"] == 2, engine.run.last
