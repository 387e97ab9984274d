"""Derivation steps computed once per source version and shared between processes.

A function decorated with :func:`step` is memoised like ``functools.lru_cache``, in one
table (:data:`_TABLE`) that :mod:`derive.model` pickles into its cache beside the model
(``build/cache/model-<digest>.pkl``): a later process (derive, codegen, the tests) starts
with the steps the model build and the derivation's shared steps already computed, for the
same sources.  The comparisons with the paper (:mod:`derive.checks`) are not steps: they
run every time.
"""
from __future__ import annotations

import contextlib
import functools
import inspect
import pickle

import sympy as sp

_TABLE: dict = {}
_PENDING: dict = {}     # key -> background process that will return it


def step(fn):
    """Memoise ``fn`` in the shared table, keyed by its qualified name and bound
    arguments (defaults applied, so ``f()`` and ``f(x=default)`` share an entry)."""
    name = f"{fn.__module__}.{fn.__qualname__}"
    sig = inspect.signature(fn)

    def key(*args, **kwargs):
        ba = sig.bind(*args, **kwargs)
        ba.apply_defaults()
        return (name, tuple(ba.arguments.items()))

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        k = key(*args, **kwargs)
        try:
            return _fresh(_TABLE[k])
        except KeyError:
            pass
        if k in _PENDING:               # promised by a background process: wait for it
            _PENDING[k].wait(k)
            if k in _TABLE:
                return _fresh(_TABLE[k])
        value = fn(*args, **kwargs)
        _TABLE[k] = value
        return _fresh(value)

    def cache_clear():
        for k in [k for k in _TABLE if k[0] == name]:
            del _TABLE[k]
    wrapper.cache_clear = cache_clear
    wrapper.key = key
    return wrapper


def _fresh(value):
    """``value`` with each mutable SymPy matrix in it (at the top or in a plain tuple, list
    or dict) copied, so that a caller that changes an entry does not change the table."""
    if isinstance(value, sp.MutableDenseMatrix):
        return value.copy()
    if type(value) in (tuple, list):
        return type(value)(_fresh(v) for v in value)
    if type(value) is dict:
        return {k: _fresh(v) for k, v in value.items()}
    return value


class _Background:
    """Steps computed in a forked process, one message per call; :meth:`wait` adds to the
    table what has arrived until a given step is there."""

    def __init__(self, calls):
        import multiprocessing as mp
        ctx = mp.get_context("fork")
        self._recv, send = ctx.Pipe(duplex=False)
        self.keys = [f.key(*a) for f, *a in calls]
        self._proc = ctx.Process(target=_background_main, args=(calls, send), daemon=True)
        self._proc.start()
        send.close()
        self._open = True

    def wait(self, key=None):
        """Take the process's results until ``key`` (every one if None) is in the table."""
        while self._open and (key is None or key not in _TABLE):
            try:
                payload = self._recv.recv_bytes()
            except EOFError:            # finished, or died: what is missing is computed here
                self._open = False
                self._proc.join()
                for k in self.keys:
                    if _PENDING.get(k) is self:
                        del _PENDING[k]
                break
            with sp.evaluate(False):    # as the model cache: the structure as built
                restore(pickle.loads(payload))



def _background_main(calls, send):
    try:
        for f, *a in calls:
            before = set(_TABLE)
            f(*a)
            new = {k: v for k, v in _TABLE.items() if k not in before}
            send.send_bytes(pickle.dumps(new, protocol=pickle.HIGHEST_PROTOCOL))
    except BaseException:               # the rest is not sent: the parent computes it
        import traceback
        traceback.print_exc()
    finally:
        send.close()


def background(calls):
    """Compute ``calls`` (``(step, *args)`` tuples) in a forked process while this one
    goes on; a step of this process that needs one of them waits for it (and gets every
    step the process computed).  Without a second CPU nothing is started.

    Returns the handle (its ``wait()`` takes every result), or None.
    """
    import os
    if len(os.sched_getaffinity(0)) < 2:
        return None
    h = _Background(calls)
    for k in h.keys:
        _PENDING[k] = h
    return h


def snapshot() -> dict:
    """The entries of the table that can be pickled (all of them today)."""
    out = {}
    for k, v in _TABLE.items():
        try:
            pickle.dumps(v, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception:           # pragma: no cover - a step returning a closure
            continue
        out[k] = v
    return out


def restore(entries: dict) -> None:
    """Add pickled entries to the table (entries computed here take precedence)."""
    for k, v in entries.items():
        _TABLE.setdefault(k, v)


def size() -> int:
    return len(_TABLE)


@contextlib.contextmanager
def isolated():
    """Run with an empty table (every step computed afresh), the table restored after."""
    global _TABLE
    saved, _TABLE = _TABLE, {}
    try:
        yield
    finally:
        _TABLE = saved


__all__ = ["step", "snapshot", "restore", "size", "isolated", "background"]
