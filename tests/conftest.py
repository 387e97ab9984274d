"""Test ordering for `make test` (pytest-xdist, whole files per process): the files that
take longest (measured with --durations) are handed out first, so that the two processes
finish together instead of one running a long file alone at the end."""

#: the slowest test files, slowest first (the others keep their order after them)
SLOW_FIRST = ("test_derive.py", "test_studies_dask.py", "test_sanitizers.py", "test_track.py",
              "test_mcu.py", "test_codegen_build.py", "test_studies.py", "test_consumer.py",
              "test_codegen_example.py", "test_model_cache.py", "test_pil.py")


def pytest_collection_modifyitems(session, config, items):
    def rank(item):
        name = item.path.name
        return SLOW_FIRST.index(name) if name in SLOW_FIRST else len(SLOW_FIRST)
    items.sort(key=rank)          # stable: the order inside a file is kept
