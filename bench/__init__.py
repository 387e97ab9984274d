"""Benchmarks, robustness sweeps and hostile-input testing of the generated C.

``python -m bench`` (``make bench``) writes ``build/bench/bench.json``, ``build/sweep/*.json``,
``docs/figures/sweep_*.png`` and ``docs/benchmarks.md``; ``python -m bench.fuzz``
(``make fuzz``) runs the libFuzzer target over every generated entry point.
"""
