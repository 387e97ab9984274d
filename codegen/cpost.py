"""Deterministic post-processing of CasADi's generated C into self-contained kernels.

CasADi's :class:`casadi.CodeGenerator` writes a complete file: a preamble of macros, the
evaluation bodies ``static int casadi_fN(arg, res, iw, w, mem)``, a few runtime helpers
(``casadi_sq``) and an exported API (``<name>_n_in``, ``<name>_work``, ...).  For the MCU
library only the bodies and the helpers they call are kept; this module

* extracts them (:func:`extract_kernels`),
* renames them to file-unique ``static`` symbols and substitutes the scalar types,
* for the single-precision build rewrites every floating literal with an ``f`` suffix and
  every ``<math.h>`` call to its ``float`` form (``sin`` -> ``sinf``, ...) (:func:`to_float`),
* and validates the result against a whitelist of tokens (:func:`validate`): anything
  CasADi might emit that this module does not know raises :class:`UnexpectedCasadiOutput`
  instead of silently producing double-precision code.

No formula is touched: the statements between the braces are CasADi's, only their
spelling of types, literals and libm names changes.
"""
from __future__ import annotations

import re

#: libm functions CasADi may call, mapped to their C99 single-precision forms.
MATH_FLOAT = {"sin": "sinf", "cos": "cosf", "tan": "tanf", "sqrt": "sqrtf", "fabs": "fabsf",
              "exp": "expf", "log": "logf", "atan2": "atan2f", "pow": "powf",
              "floor": "floorf", "ceil": "ceilf", "fmin": "fminf", "fmax": "fmaxf",
              "asin": "asinf", "acos": "acosf", "atan": "atanf", "sinh": "sinhf",
              "cosh": "coshf", "tanh": "tanhf", "log10": "log10f", "fmod": "fmodf",
              "copysign": "copysignf", "erf": "erff", "expm1": "expm1f", "log1p": "log1pf"}

#: CasADi runtime helpers whose definition is a pure scalar expression (kept, made static).
HELPERS = ("casadi_sq", "casadi_sign")
#: CasADi runtime helpers that are a libm function under another name (their definitions
#: carry C89 fallbacks behind preprocessor tests): calls are renamed, definitions dropped.
LIBM_ALIASES = {"casadi_fabs": "fabs", "casadi_fmin": "fmin", "casadi_fmax": "fmax"}

_FLOAT_LIT = re.compile(
    r"(?<![\w.])((?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+)(?![\w.])")
_BODY_START = re.compile(r"^static int (casadi_f\d+)\(const casadi_real\*\* arg, "
                         r"casadi_real\*\* res, casadi_int\* iw, casadi_real\* w, int mem\) \{$",
                         re.M)
_HELPER_DEF = re.compile(r"^casadi_real (casadi_\w+)\((.*)$", re.M)
_KEYWORDS = {"static", "const", "int", "float", "double", "return", "if", "else", "void"}


#: CasADi's pre-C99 fallback inside a helper (fmin/fmax); the library is C99, keep that branch.
_C99 = re.compile(r"/\* Pre-c99 compatibility \*/\n#if __STDC_VERSION__ < 199901L\n.*?\n#else\n(.*?\n)#endif\n",
                  re.S)


class UnexpectedCasadiOutput(RuntimeError):
    """CasADi's generated C contains a construct this post-processor does not handle."""


def _block(src, start):
    """The text from ``start`` to the matching closing brace (inclusive)."""
    depth = 0
    for i in range(src.index("{", start), len(src)):
        if src[i] == "{":
            depth += 1
        elif src[i] == "}":
            depth -= 1
            if depth == 0:
                return src[start:i + 1]
    raise UnexpectedCasadiOutput("unbalanced braces in CasADi output")


def extract_kernels(src):
    """Kernel bodies and helper definitions of one CasADi-generated file.

    Parameters
    ----------
    src : str
        Text written by :meth:`casadi.CodeGenerator.generate`.

    Returns
    -------
    helpers : list of (str, str)
        ``(name, definition)`` of each runtime helper, in file order.
    bodies : list of (str, str)
        ``(casadi_fN, definition)`` of each evaluation body, in file order.
    """
    helpers = []
    for mt in _HELPER_DEF.finditer(src):
        name = mt.group(1)
        if name in LIBM_ALIASES:
            continue
        if name not in HELPERS:
            raise UnexpectedCasadiOutput(f"unknown CasADi runtime helper {name}")
        helpers.append((name, _C99.sub(r"\1", _block(src, mt.start()))))
    bodies = [(mt.group(1), _block(src, mt.start())) for mt in _BODY_START.finditer(src)]
    if not bodies:
        raise UnexpectedCasadiOutput("no evaluation body found in CasADi output")
    return helpers, bodies


def rename(text, mapping):
    """Replace whole identifiers by ``mapping`` (one pass, so no chained renames)."""
    if not mapping:
        return text
    pat = re.compile(r"\b(" + "|".join(map(re.escape, sorted(mapping, key=len, reverse=True)))
                     + r")\b")
    return pat.sub(lambda mt: mapping[mt.group(1)], text)


def to_float(text):
    """Single-precision spelling: ``f``-suffixed literals and ``float`` libm calls."""
    text = _FLOAT_LIT.sub(lambda mt: mt.group(1) + "f", text)
    return rename(text, MATH_FLOAT)


def validate(text, allowed_calls, real):
    """Raise unless ``text`` uses only known identifiers, calls and literals.

    Parameters
    ----------
    text : str
        Post-processed kernels (comments removed by the caller or absent).
    allowed_calls : set of str
        Identifiers that may appear before ``(``.
    real : {"double", "float"}
    """
    code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    for mt in re.finditer(r"\b([A-Za-z_]\w*)\s*\(", code):
        if mt.group(1) not in allowed_calls | _KEYWORDS:
            raise UnexpectedCasadiOutput(f"call of {mt.group(1)!r} is not whitelisted")
    bare = re.sub(r"(?<![\w.])((?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+)f?(?![\w.])",
                  "0", code)
    idents = set(re.findall(r"\b[A-Za-z_]\w*\b", bare))
    known = allowed_calls | _KEYWORDS | {"arg", "res", "iw", "w", "mem", "x", "y"}
    odd = {s for s in idents if s not in known and not re.fullmatch(r"a\d+", s)}
    if odd:
        raise UnexpectedCasadiOutput(f"unexpected identifiers {sorted(odd)}")
    if real == "float":
        if "double" in idents:
            raise UnexpectedCasadiOutput("'double' in single-precision kernel")
        for mt in _FLOAT_LIT.finditer(code):
            if code[mt.end():mt.end() + 1] != "f":
                raise UnexpectedCasadiOutput(f"double literal {mt.group(1)} in float kernel")
        if idents & set(MATH_FLOAT):
            raise UnexpectedCasadiOutput(
                f"double libm call {sorted(idents & set(MATH_FLOAT))} in float kernel")


_ARG_GUARD = re.compile(r"\barg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0")
_RES_GUARD = re.compile(r"\bif \(res\[(\d+)\]!=0\) res\[\1\]")


def strip_null_guards(text, keep_res=()):
    """Drop CasADi's null-pointer tests on ``arg[i]`` / ``res[i]``.

    The kernels are ``static`` and called only from the entry points, which pass a
    non-null pointer for every input and every output the kernel writes; the tests only
    cost code size (about 8 % of the exact controller's text on a Cortex-M4F).  The tests
    on the output ports in ``keep_res`` stay: the entry point passes NULL there when that
    output is not wanted (the controller's diagnostics), and the compiler then sinks the
    computations only those outputs use into the tests.
    """
    text = _ARG_GUARD.sub(lambda mt: f"arg[{mt.group(1)}][{mt.group(2)}]", text)
    return _RES_GUARD.sub(lambda mt: mt.group(0) if int(mt.group(1)) in keep_res
                          else f"res[{mt.group(1)}]", text)


def kernel_source(src, names, prefix, real, cint="int", keep_res=None):
    """The post-processed kernels of one CasADi file, ready to paste into a C file.

    Parameters
    ----------
    src : str
        CasADi-generated file.
    names : list of str
        New (static) name for each evaluation body ``casadi_f0, casadi_f1, ...`` in order.
    prefix : str
        Prefix for the helpers (``casadi_sq`` -> ``<prefix>_sq``).
    real : {"double", "float"}
    cint : str
        C type for ``casadi_int``.
    keep_res : dict, optional
        New kernel name -> output ports whose null-pointer tests stay
        (:func:`strip_null_guards`).

    Returns
    -------
    str
    """
    helpers, bodies = extract_kernels(src)
    if len(bodies) != len(names):
        raise UnexpectedCasadiOutput(f"expected {len(names)} bodies, found {len(bodies)}")
    mapping = {h: prefix + h[len("casadi"):] for h, _ in helpers}
    mapping.update({b: n for (b, _), n in zip(bodies, names)})
    mapping.update({"casadi_real": real, "casadi_int": cint})
    mapping.update(LIBM_ALIASES)
    keep_res = keep_res or {}
    parts = []
    for _, text in helpers:
        parts.append(rename("static " + text, mapping))
    for (body, text), name in zip(bodies, names):
        head, rest = text.split("{", 1)
        parts.append(strip_null_guards(rename(head + "{\n  (void)iw; (void)w; (void)mem;" + rest,
                                              mapping), keep_res.get(name, ())))
    out = "\n\n".join(parts)
    if real == "float":
        out = to_float(out)
    validate(out, set(mapping.values()) | (set(MATH_FLOAT.values()) if real == "float"
                                           else set(MATH_FLOAT)), real)
    return out + "\n"


def move_input(text, port, entry, new_port):
    """Kernels that read entry ``entry`` of input ``port`` from ``arg[new_port][0]``
    instead (the caller passes a value of its own there, e.g. the heading reference in the
    representation nearest the heading, without copying the rest of the port).  Only the
    indexing changes; refused if the new port is already read."""
    if re.search(rf"\barg\[{new_port}\]", text):
        raise UnexpectedCasadiOutput(f"arg[{new_port}] is already an input of the kernels")
    moved, n = re.subn(rf"\barg\[{port}\]\[{entry}\]", f"arg[{new_port}][0]", text)
    if n == 0:
        raise UnexpectedCasadiOutput(f"the kernels do not read arg[{port}][{entry}]")
    return moved


def work_usage(src):
    """Whether the evaluation bodies of ``src`` touch ``iw`` and ``w`` at all.

    CasADi 3.8 keeps scalar temporaries in local variables (``avoid_stack`` off), so the
    work vectors it declares (``sz_w``) are usually unused; the entry point then allocates a
    one-element dummy instead of ``sz_w`` reals of stack.

    Returns
    -------
    (bool, bool)
        ``(uses_iw, uses_w)``.
    """
    _, bodies = extract_kernels(src)
    code = "".join(text.split("{", 1)[1] for _, text in bodies)
    return (re.search(r"\biw\b", code) is not None, re.search(r"\bw\b", code) is not None)


_ARG_REF = re.compile(r"\barg\[(\d+)\]\[(\d+)\]")
_RES_REF = re.compile(r"\bres\[(\d+)\]\[(\d+)\]")
_RES_TEST = re.compile(r"\bif \(res\[(\d+)\]!=0\) ")


def lane_kernels(kernels, lanes_macro="WMR_LANES"):
    """Lane versions of post-processed kernels (the output of :func:`kernel_source`, double).

    Each kernel ``static int K(arg, res, iw, w, mem)`` becomes
    ``static inline void K_lanes(const double *const *arg, double *const *res)``: entry ``j`` of
    port ``i`` of lane ``l`` is ``arg[i][j * WMR_LANES + l]`` (structure of arrays), and the
    body runs in a ``#pragma omp simd`` loop over the lanes.  The statements are
    CasADi's: only the indexing of the ports changes.  Helpers (``*_sq``) are kept as they
    are.  Kernels that use the work vectors are refused (CasADi 3.8 keeps temporaries in
    locals).  Null tests on output ports are dropped: every port gets an array.

    Returns
    -------
    str
    """
    helpers, parts = [], []
    pos = 0
    for mt in re.finditer(r"^static int (\w+)\(const double\*\* arg, double\*\* res, int\* iw, "
                          r"double\* w, int mem\) \{$", kernels, re.M):
        helpers.append(kernels[pos:mt.start()])
        text = _block(kernels, mt.start())
        pos = mt.start() + len(text)
        body = text.split("{", 1)[1].rsplit("return 0;", 1)[0]
        body = body.replace("(void)iw; (void)w; (void)mem;", "")
        if re.search(r"\b(iw|w|mem)\b", body):
            raise UnexpectedCasadiOutput(f"{mt.group(1)} uses the work vectors; no lane form")
        ins = sorted({int(m.group(1)) for m in _ARG_REF.finditer(body)})
        outs = sorted({int(m.group(1)) for m in _RES_REF.finditer(body)})
        body = _ARG_REF.sub(lambda m: f"A{m.group(1)}[{m.group(2)} * {lanes_macro} + l]", body)
        body = _RES_REF.sub(lambda m: f"R{m.group(1)}[{m.group(2)} * {lanes_macro} + l]", body)
        body = _RES_TEST.sub("", body)
        ptrs = "".join(f"  const double *restrict A{i} = arg[{i}];\n" for i in ins)
        ptrs += "".join(f"  double *restrict R{i} = res[{i}];\n" for i in outs)
        lines = [ln for ln in body.strip("\n").split("\n") if ln.strip()]
        parts.append(f"static inline void {mt.group(1)}_lanes(const double *const *arg, "
                     f"double *const *res)\n"
                     f"{{\n{ptrs}  int l;\n#pragma omp simd\n  for (l = 0; l < {lanes_macro}; ++l) {{\n"
                     + "\n".join("  " + ln for ln in lines) + "\n  }\n}\n")
    if not parts:
        raise UnexpectedCasadiOutput("no kernel found")
    helpers.append(kernels[pos:])
    head = re.sub(r"^static ", "static inline ", "".join(h for h in helpers if h.strip()), flags=re.M)
    return (head.strip() + "\n\n" if head.strip() else "") + "\n".join(parts)
