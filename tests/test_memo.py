"""Derivation steps memoised in one table (derive.memo), shared through the model cache."""
import sympy as sp

from derive import memo


calls = []


@memo.step
def _square(x, k=2):
    calls.append((x, k))
    return sp.Symbol("a") ** k * x


def test_a_step_runs_once_per_bound_arguments():
    calls.clear()
    with memo.isolated():
        a = _square(3)
        assert _square(3, 2) is a and _square(x=3, k=2) is a     # defaults bound
        assert _square(3, k=3) is not a
        assert calls == [(3, 2), (3, 3)]
        snap = memo.snapshot()
    assert len(snap) == 2
    calls.clear()
    with memo.isolated():
        memo.restore(snap)
        assert _square(3) == a and calls == []      # restored: not recomputed
        _square.cache_clear()
        _square(3)
        assert calls == [(3, 2)]
    with memo.isolated():
        assert memo.size() == 0


@memo.step
def _pid_of_computation(tag):
    import os
    calls.append(tag)
    return os.getpid()


@memo.step
def _fails(tag):
    import os
    if tag == "in-child" and os.getpid() != PARENT:
        raise RuntimeError("a step that fails in the background process")
    return os.getpid()


PARENT = None


def test_a_background_step_is_computed_in_another_process_and_waited_for():
    import os
    global PARENT
    PARENT = os.getpid()
    calls.clear()
    with memo.isolated():
        h = memo.background([(_pid_of_computation, "a"), (_fails, "in-child")])
        assert h is not None                      # the test machine has two CPUs
        assert _pid_of_computation("a") != os.getpid()   # waited for, not computed here
        assert calls == []
        # the second step raised in the child: nothing arrives, it is computed here
        assert _fails("in-child") == os.getpid()
        h.wait()
        assert memo.size() == 2
