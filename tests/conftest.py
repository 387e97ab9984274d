"""Test ordering for `make test` (pytest-xdist, whole files per process): the files that
take longest (measured with --durations) are handed out first, so that the two processes
finish together instead of one running a long file alone at the end."""
import pathlib

#: the slowest test files, slowest first (the others keep their order after them); the
#: Makefile passes --no-loadscope-reorder, else pytest-xdist hands files out by their
#: number of tests instead
SLOW_FIRST = ("test_studies_dask.py", "test_derive.py", "test_codegen_build.py",
              "test_model_cache.py", "test_codegen_example.py", "test_track.py",
              "test_consumer.py", "test_mcu.py", "test_studies.py", "test_harness_crosscheck.py",
              "test_batch.py", "test_codegen_c.py", "test_sanitizers.py", "test_pil.py",
              "test_codegen_ub.py")
_stale = [n for n in SLOW_FIRST if not (pathlib.Path(__file__).parent / n).is_file()]
if _stale:
    raise RuntimeError(f"tests/conftest.py: SLOW_FIRST names no test file {_stale}")


def pytest_collection_modifyitems(session, config, items):
    def rank(item):
        name = item.path.name
        return SLOW_FIRST.index(name) if name in SLOW_FIRST else len(SLOW_FIRST)
    items.sort(key=rank)          # stable: the order inside a file is kept
