"""Code generation: the derived model (:func:`derive.model.build_model`) to C via CasADi.

Pipeline (``python -m codegen --out generated_c``; ``--check`` diffs instead of writing):

* :mod:`codegen.sx` -- SymPy expressions of each ``FunctionSpec`` to CasADi SX functions;
* :mod:`codegen.registry` -- one :class:`~codegen.registry.CFunction` per model function
  (CasADi CSE, the guarded denominator), :class:`~codegen.registry.GenerateContext` renders
  ``wmr.h`` and a double and a float C file per function;
* :mod:`codegen.cpost` -- turns CasADi's generated C into static kernels, single precision
  for the float build, and rejects anything unexpected;
* ``codegen/c/`` -- hand-written templates (header, entry points, status helpers, the MCU
  test program); they contain no formula;
* :mod:`codegen.mcu` -- the Cortex-M4F build, QEMU golden-vector run and ``size.json``;
* :mod:`codegen.sampling`, :mod:`codegen.clib` -- random valid inputs and the ctypes
  loader used by the tests and the golden vectors.
"""
