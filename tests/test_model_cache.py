"""The model cache (build/cache/model-<digest>.pkl): what a process loads is exactly what
the derivation builds, and the key follows every source of derive/."""
import shutil

import sympy as sp

from derive import model as M


def _fingerprint(m):
    out = []
    for f in m.functions:
        out.append((f.name, f.kind, f.equations, f.rules, f.ordered, f.state_io,
                    sp.srepr(f.singular_numerator) if f.singular_numerator is not None else None))
        for port in (*f.inputs, *f.outputs):
            out.append((port.name, port.names, port.units, tuple(sp.srepr(e) for e in port.entries)))
    return out


def test_the_cached_model_is_the_built_model():
    cached = M.build_model()
    assert (M.CACHE_DIR / f"model-{M.source_digest()}.pkl").exists()
    fresh = M._build_model()
    assert _fingerprint(cached) == _fingerprint(fresh)
    assert cached.notes == fresh.notes
    # and the expressions are usable as built ones: same value at a point
    e = cached.function("ctrl_exact").outputs[0].entries[0]
    f = fresh.function("ctrl_exact").outputs[0].entries[0]
    pt = {s: 0.3 + 0.1 * i for i, s in enumerate(sorted(f.free_symbols, key=sp.default_sort_key))}
    assert abs(complex(e.evalf(subs=pt)) - complex(f.evalf(subs=pt))) < 1e-12


def test_the_key_follows_the_sources(tmp_path):
    src = tmp_path / "derive"
    shutil.copytree(M.pathlib.Path(M.__file__).parent, src,
                    ignore=shutil.ignore_patterns("__pycache__"))
    assert M.source_digest(src) == M.source_digest()
    f = src / "sec4_tracking.py"
    f.write_text(f.read_text() + "\n# a comment changes the key\n")
    assert M.source_digest(src) != M.source_digest()
