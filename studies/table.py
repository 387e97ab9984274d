"""The study table: one row per case (inputs, then metrics), Parquet with provenance."""
from __future__ import annotations

import json
import os
import pathlib
import subprocess

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from harness import batch, csim

#: metric columns (harness.batch.METRICS, status counts, final state)
METRIC_COLUMNS = (*batch.METRICS, *(f"status_count_{i}" for i in range(batch.NSTATUS + 1)))


#: version of the table layout (part of every chunk's cache key)
FORMAT = 4

#: times that may not exist (not settled, never reached): null in the table, NaN in C
NULL_IF_NAN = ("settling_time", "first_time_band", "reached_at", "held_since",
               "max_error_after_reach", "last_slip_t")


def chunk_table(inputs, res):
    """A pyarrow table from the input columns and the batch results of one chunk."""
    cols = {}
    for k, v in inputs.items():
        cols[k] = pa.array(v) if k != "variant" else pa.array(v, pa.string())
    for m in batch.METRICS:
        v = res[m]
        if m in ("diverged", "ever_reached", "held_to_end"):
            cols[m] = pa.array(v.astype(bool))
        elif m in NULL_IF_NAN:
            cols[m] = pa.array(v, mask=np.isnan(v))      # null: never happened
        else:
            cols[m] = pa.array(v)
    for i in range(batch.NSTATUS + 1):
        cols[f"status_count_{i}"] = pa.array(res["status_count"][:, i])
    for i, name in enumerate(("x", "y", "theta", "omega_r", "omega_l")):
        cols[f"final_{name}"] = pa.array(res["x_final"][:, i])
    return pa.table(cols)


def write_atomic(tab, path, prov=None):
    """Write a chunk (with its provenance in the schema metadata) by rename: a reader, or a
    resumed study, sees the whole file or none (the temporary name starts with "_", which
    a dataset reader ignores)."""
    path = pathlib.Path(path)
    if prov is not None:
        tab = tab.replace_schema_metadata({"studies.chunk": json.dumps(prov, sort_keys=True)})
    tmp = path.with_name(f"_{path.name}.tmp{os.getpid()}")
    pq.write_table(tab, tmp)
    os.replace(tmp, path)


_MACHINE = {}


def _machine():
    """CPU model, compiler (first line of its --version) of this process's machine."""
    if not _MACHINE:
        cpu = "unknown"
        try:
            for line in open("/proc/cpuinfo"):
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
        except OSError:
            pass
        try:
            cc = subprocess.run([os.environ.get("CC", "cc"), "--version"], capture_output=True, text=True,
                                check=True).stdout.splitlines()[0]
        except (OSError, subprocess.CalledProcessError, IndexError, AttributeError):
            cc = "unknown"
        _MACHINE.update(cpu=cpu, compiler=cc)
    return dict(_MACHINE)


def chunk_provenance(where, ident, t_start, t_end):
    """Who computed a chunk, on what, with which code, when."""
    return {"worker": where, **_machine(), "cflags": list(batch.CFLAGS),
            "packages": ident.get("versions"), "code_identity": {k: v for k, v in ident.items()
                                                                 if k != "versions"},
            "start": _iso(t_start), "end": _iso(t_end), "pid": os.getpid()}


def _iso(t):
    import time
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(t)) + f".{int(t % 1 * 1000):03d}Z"


def write_companion(folder, prov):
    """``_study.json`` of a dataset: the study and the run-independent provenance."""
    folder = pathlib.Path(folder)
    tmp = folder / f"_study.json.tmp{os.getpid()}"
    tmp.write_text(json.dumps(prov, indent=1, sort_keys=True) + "\n")
    os.replace(tmp, folder / "_study.json")


def chunk_records(folder):
    """The provenance of every chunk file of a dataset, in chunk order."""
    out = []
    for f in sorted(pathlib.Path(folder).glob("chunk-*.parquet")):
        meta = pq.read_schema(f).metadata or {}
        out.append(json.loads(meta.get(b"studies.chunk", b"{}")))
    return out


def git_commit():
    """(commit, dirty) of the checkout, or ("unknown", None) outside git."""
    try:
        c = subprocess.run(["git", "rev-parse", "HEAD"], cwd=csim.ROOT, capture_output=True,
                           text=True, check=True).stdout.strip()
        d = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=csim.ROOT,
                           capture_output=True, text=True, check=True).stdout.strip()
        return c, bool(d)
    except (OSError, subprocess.CalledProcessError):
        return "unknown", None


def provenance(study, code, n, nchunks, ident=None):
    commit, dirty = git_commit()
    return {"study": json.loads(study.to_json()), "study_sha256": study.digest(),
            "git_commit": commit, "git_dirty": dirty,
            "generated_c_sha256": batch.generated_hash(), "code_sha256": code,
            "code_identity": ident or {}, "cflags": list(batch.CFLAGS), "cases": n,
            "chunks": nchunks, "format": FORMAT, "layout": "one Parquet file per chunk "
            "(chunk-<k>.parquet, case order), read as one pyarrow.dataset"}


def read(path):
    """(table, provenance dict) of a study dataset (a folder with ``_study.json``) or of a
    single-file table of an earlier layout (provenance in its schema metadata)."""
    path = pathlib.Path(path)
    if path.is_dir():
        import pyarrow.dataset as ds
        tab = ds.dataset(path, format="parquet").to_table()
        comp = path / "_study.json"
        return tab.replace_schema_metadata(None), (json.loads(comp.read_text())
                                                   if comp.is_file() else {})
    tab = pq.read_table(path)
    meta = tab.schema.metadata or {}
    return tab, json.loads(meta.get(b"studies.provenance", b"{}"))
