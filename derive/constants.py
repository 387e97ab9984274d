"""Plain values of the derivation that the harness and the studies need at run time: the
names and units of the parameters and gains, and the robust extension's defaults.

Free of SymPy, so that a process that only runs the generated C (a simulation, a Dask
worker, a command-line refusal) does not import it (2.5 s per process here).
:mod:`derive.symbols` and :mod:`derive.ext_robust` take these from here.
"""
from __future__ import annotations

#: Table 1 parameters, in the order of :data:`derive.symbols.PARAMS`.
PARAM_NAMES = ("r", "L", "m", "I", "d")
PARAM_UNITS = ("m", "m", "kg", "kg*m^2", "m")
#: Table 2 gains, in the order of :data:`derive.symbols.GAINS`.
GAIN_NAMES = ("k1", "k2", "k3", "k4", "k5")

#: Robust extension (our choice; see the report's Extensions section): default integral
#: gains c1, c2, l_o, gamma_b; bounds of the integrals chi; bounds of b relative to the
#: controller's r/(2L).
DEFAULT_RGAINS = (1.0, 1.0, 10.0, 1.0)
DEFAULT_CHI_MAX = (1.0, 1.0)
DEFAULT_B_RANGE = (0.5, 1.5)

__all__ = ["PARAM_NAMES", "PARAM_UNITS", "GAIN_NAMES", "DEFAULT_RGAINS", "DEFAULT_CHI_MAX",
           "DEFAULT_B_RANGE"]
