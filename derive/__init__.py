"""The derivation of the paper's equations (SymPy), one module per section."""
import os

# SymPy memoises its constructors and many of its algorithms in an LRU cache of 1000 entries
# unless told otherwise; the derivation's simplifications keep far more intermediate forms
# alive, and with 40000 entries the equation checks took 5-8 % less CPU in interleaved runs (the
# results are the same).  Effective only when sympy is first imported after this package.
os.environ.setdefault("SYMPY_CACHE_SIZE", "40000")
