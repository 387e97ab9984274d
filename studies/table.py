"""The study table: one row per case (inputs, then metrics), Parquet with provenance."""
from __future__ import annotations

import json
import os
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


def write_atomic(tab, path):
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    pq.write_table(tab, tmp)
    os.replace(tmp, path)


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


def provenance(study, code, n, nchunks):
    commit, dirty = git_commit()
    return {"study": json.loads(study.to_json()), "study_sha256": study.digest(),
            "git_commit": commit, "git_dirty": dirty,
            "generated_c_sha256": batch.generated_hash(), "code_sha256": code,
            "cflags": list(batch.CFLAGS), "cases": n, "chunks": nchunks}


def concat(files, nchunks, path, prov):
    """Stream the chunk files in order into one Parquet file (one chunk in memory at a time)."""
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    writer = None
    try:
        for k in range(nchunks):
            tab = pq.read_table(files[k])
            if writer is None:
                schema = tab.schema.with_metadata({"studies.provenance": json.dumps(prov, sort_keys=True)})
                writer = pq.ParquetWriter(tmp, schema)
            writer.write_table(tab.replace_schema_metadata(schema.metadata))
    finally:
        if writer is not None:
            writer.close()
    os.replace(tmp, path)
    return path


def read(path):
    """(table, provenance dict)."""
    tab = pq.read_table(path)
    meta = tab.schema.metadata or {}
    return tab, json.loads(meta.get(b"studies.provenance", b"{}"))
