"""Benchmarks, robustness sweeps and hostile-input testing of the generated C (issue 5).

``python -m bench`` (``make bench``) writes ``build/bench/bench.json``, ``build/sweep/*.json``,
``docs/figures/sweep_*.png`` and ``docs/benchmarks.md``; ``python -m bench.fuzz``
(``make fuzz``) runs the libFuzzer target over every generated entry point.
"""
