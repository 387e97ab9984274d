"""Table 1 parameters and Table 2 gains, loaded from ``tables.toml`` with their units.

Derived quantities (``a``, ``b``, ``gamma1..gamma3``) are computed from the symbolic
definitions of :mod:`derive.sec2_model` / :mod:`derive.sec3_normal_form`, never typed.
"""
from __future__ import annotations

import math
import pathlib
import tomllib
from dataclasses import dataclass

from . import constants as C

TABLES_PATH = pathlib.Path(__file__).with_name("tables.toml")


class InvalidParameter(ValueError):
    """A physical parameter or gain is outside its valid range."""


@dataclass(frozen=True)
class Physical:
    """Physical parameters of Table 1 (SI units).

    Notes
    -----
    ``L`` is half the wheel track (the paper's table gives ``2L``).  ``d`` is the signed
    offset of the centre of mass along the heading, p_c = p0 - d (cos theta, sin theta)
    (:data:`derive.sec2_model.SIGMA` = -1): d > 0 behind the axle (the paper's case),
    d < 0 ahead of it.  ``I`` is the inertia about p0, so I >= m d^2 (refused otherwise).
    """

    r: float
    L: float
    m: float
    I: float
    d: float

    def __post_init__(self):
        for name in C.PARAM_NAMES:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise InvalidParameter(f"parameter {name}={v!r} is not a finite number")
            if name != "d" and v <= 0:
                raise InvalidParameter(f"parameter {name}={v} must be > 0")
        if self.I < self.m * self.d ** 2:
            raise InvalidParameter(
                f"I={self.I} < m d^2 = {self.m * self.d ** 2:g}: I is the inertia about p0, "
                "I = I_c + m d^2 with I_c >= 0 the central inertia, so I >= m d^2")

    def as_tuple(self):
        """Values in the order of :data:`derive.symbols.PARAMS` (r, L, m, I, d)."""
        return tuple(getattr(self, n) for n in C.PARAM_NAMES)

    def subs(self):
        """SymPy substitution dict."""
        from . import symbols as S
        return dict(zip(S.PARAMS, self.as_tuple()))


@dataclass(frozen=True)
class Gains:
    """Controller gains k1..k5 of Table 2 (all must be positive, Props. 4-6, Thms. 1-2)."""

    k1: float
    k2: float
    k3: float
    k4: float
    k5: float

    def __post_init__(self):
        for name in C.GAIN_NAMES:
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)) or v <= 0:
                raise InvalidParameter(f"gain {name}={v!r} must be a finite number > 0")

    def as_tuple(self):
        return tuple(getattr(self, n) for n in C.GAIN_NAMES)

    def subs(self):
        from . import symbols as S
        return dict(zip(S.GAINS, self.as_tuple()))

    def theorem3_c1(self):
        """Condition C1 of Theorem 3: ``(k1+k2)^2 - 4(1+k1 k2)``, must be > 0."""
        return (self.k1 + self.k2) ** 2 - 4.0 * (1.0 + self.k1 * self.k2)


def load_tables(path=TABLES_PATH):
    """Raw TOML content of Tables 1-3."""
    with open(path, "rb") as fh:
        return tomllib.load(fh)


def table1(path=TABLES_PATH) -> Physical:
    """Physical parameters of Table 1 (``L`` = ``2L`` / 2)."""
    t = load_tables(path)["table1"]
    return Physical(r=t["r"]["value"], L=t["two_L"]["value"] / 2.0, m=t["m"]["value"],
                    I=t["I"]["value"], d=t["d"]["value"])


def table2(task: str, path=TABLES_PATH) -> Gains:
    """Gains of Table 2 for ``task`` in {"tracking", "posture"}."""
    t = load_tables(path)["table2"]
    if task not in t:
        raise InvalidParameter(f"unknown task {task!r}; expected one of {sorted(t)}")
    t = t[task]
    return Gains(*(float(t[n]) for n in C.GAIN_NAMES))


def table2_extra(task: str, path=TABLES_PATH) -> dict:
    """Non-gain entries of Table 2 (heading rate, initial postures)."""
    t = load_tables(path)["table2"][task]
    return {k: v for k, v in t.items() if k not in C.GAIN_NAMES}


def table3(path=TABLES_PATH) -> dict:
    """Printed RMSE of Table 3."""
    return load_tables(path)["table3"]
