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


@memo.step
def _matrices():
    calls.append("m")
    return sp.Matrix([[1, 2]]), {"g": sp.Matrix([3])}, sp.Symbol("s")


def test_a_step_hands_out_copies_of_its_matrices():
    """Changing an entry of a returned matrix (at the top, in a tuple or in a dict) does not
    change what the next call returns; the step still runs once."""
    calls.clear()
    with memo.isolated():
        a, b, s = _matrices()
        a[0, 0] = 99
        b["g"][0] = 99
        a2, b2, s2 = _matrices()
        assert a2 == sp.Matrix([[1, 2]]) and b2["g"] == sp.Matrix([3]) and s2 is s
        assert calls == ["m"]


def test_the_derivation_raises_sympy_s_cache_unless_the_user_set_it():
    """derive sets SYMPY_CACHE_SIZE before sympy is imported (a user's value is kept)."""
    import os
    import subprocess
    import sys
    code = "import derive, sympy.core.cache as c; print(c.SYMPY_CACHE_SIZE)"
    env = {k: v for k, v in os.environ.items() if k != "SYMPY_CACHE_SIZE"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True).stdout.split()
    assert out == ["40000"]
    out = subprocess.run([sys.executable, "-c", code], env={**env, "SYMPY_CACHE_SIZE": "500"},
                         capture_output=True, text=True, check=True).stdout.split()
    assert out == ["500"]
