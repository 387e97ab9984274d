"""The model cache (build/cache/model-<digest>.pkl): what a process loads is exactly what
the derivation builds, and the key follows every source of derive/."""
import shutil

import sympy as sp

from derive import memo, model as M


def _fingerprint(m):
    out = []
    for f in m.functions:
        out.append((f.name, f.kind, f.equations, f.rules, f.ordered, f.state_io,
                    sp.srepr(f.singular_numerator) if f.singular_numerator is not None else None))
        for port in (*f.inputs, *f.outputs):
            out.append((port.name, port.names, port.units, tuple(sp.srepr(e) for e in port.entries)))
    return out


def test_the_cached_model_is_the_built_model(tmp_path):
    """``python -m derive.model`` (make model) builds the model and writes a cache that
    another process loads (its classes are derive.model's, not __main__'s): what it loads
    is what this process's cache holds, and the derivation steps saved with it are those
    computed afresh."""
    import os
    import pickle
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-m", "derive.model"],
                       env={**os.environ, "WMR_CACHE_DIR": str(tmp_path)},
                       capture_output=True, text=True, cwd=M.pathlib.Path(M.__file__).parents[1])
    assert r.returncode == 0 and "built" in r.stdout, (r.stdout, r.stderr)
    (path,) = tmp_path.glob("model-*.pkl")
    assert b"__main__" not in path.read_bytes()
    with sp.evaluate(False):
        saved = pickle.loads(path.read_bytes())
    fresh = saved["model"]                  # built by that process from scratch
    cached = M.build_model()
    assert (M.CACHE_DIR / f"model-{M.source_digest()}.pkl").exists()
    assert _fingerprint(cached) == _fingerprint(fresh)
    assert cached.notes == fresh.notes
    # and the expressions are usable as built ones: same value at a point
    e = cached.function("ctrl_exact").outputs[0].entries[0]
    f = fresh.function("ctrl_exact").outputs[0].entries[0]
    pt = {s: 0.3 + 0.1 * i for i, s in enumerate(sorted(f.free_symbols, key=sp.default_sort_key))}
    assert abs(complex(e.evalf(subs=pt)) - complex(f.evalf(subs=pt))) < 1e-12
    # a derivation step saved with the model is the step computed again
    from derive import sec4_tracking as s4
    key = [k for k in saved["steps"] if k[0] == "derive.sec4_tracking.controller"
           and dict(k[1])["variant"] == "exact"]
    assert key, sorted({k[0] for k in saved["steps"]})
    with memo.isolated():
        again = s4.controller("exact")
    assert [sp.srepr(x) for x in saved["steps"][key[0]]["tau"]] == \
        [sp.srepr(x) for x in again["tau"]]


def test_the_key_follows_the_sources(tmp_path):
    src = tmp_path / "derive"
    shutil.copytree(M.pathlib.Path(M.__file__).parent, src,
                    ignore=shutil.ignore_patterns("__pycache__"))
    assert M.source_digest(src) == M.source_digest()
    f = src / "sec4_tracking.py"
    f.write_text(f.read_text() + "\n# a comment changes the key\n")
    assert M.source_digest(src) != M.source_digest()



def test_without_a_cache_nothing_is_built_and_one_spec_is_the_models(tmp_path):
    """`make derive` on a fresh clone does not build the model for its records: with no
    cache, load_cached() builds nothing and spec("track") is the tracking kernel built
    alone by the code the model uses, equal to the model's."""
    import os
    import subprocess
    import sys
    code = ("import sys; sys.path.insert(0, 'tests')\n"
            "from derive import model as M\n"
            "from test_model_cache import _fingerprint\n"
            "assert M.load_cached() is None\n"
            "one = M.spec('track')\n"
            "assert not M.build_model.cache_info().currsize\n"
            "print(repr(_fingerprint(M.WMRModel((one,)))))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env={**os.environ, "WMR_CACHE_DIR": str(tmp_path)},
                       cwd=M.pathlib.Path(M.__file__).parents[1])
    assert r.returncode == 0, r.stderr
    assert list(tmp_path.iterdir()) == []
    whole = M.build_model().function("track")
    assert r.stdout.strip() == repr(_fingerprint(M.WMRModel((whole,))))
