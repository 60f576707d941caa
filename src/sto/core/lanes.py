"""C code of a CasADi SX function evaluated at two points at once, in the two lanes of a
vector of two doubles.

The step derivatives of :mod:`sto.core.codegen` are evaluated at M independent points
(one per RK4 step). CasADi's generated C evaluates one point per call, a straight line
of scalar operations; the code written here runs the same straight line on a pair of
points, every operation applied lane by lane (GCC's and clang's ``vector_size``
extension: SSE2 on x86-64, which every x86-64 CPU has, NEON on arm64). An addition,
subtraction, multiplication or division of two lanes rounds each lane as the scalar
operation does (IEEE 754), and a library function (``sin``, ``pow``, ...) is called on
each lane alone, so the numbers are those of CasADi's code and of its virtual machine,
bit for bit, in about half the instructions (benchmarks/RESULTS.md, 'The step kernels';
four lanes, two SSE2 registers a value, were slower than two). The code follows
CasADi's own instruction list (``Function.instruction_id`` and its companions): an
operation not in the tables below gives None, and the caller keeps CasADi's code.
"""

from __future__ import annotations

import math

__all__ = ["pair_source"]


def _tables():
    """The C of each supported CasADi operation: binary, unary, libm of one and of two
    arguments (CasADi's own spelling of each, ``casadi_math<T>::print``)."""
    import casadi as ca

    binary = {ca.OP_ADD: "({0}+{1})", ca.OP_SUB: "({0}-{1})", ca.OP_MUL: "({0}*{1})"}
    binary[ca.OP_DIV] = "({0}/{1})"
    unary = {ca.OP_NEG: "(-{0})", ca.OP_SQ: "({0}*{0})"}
    unary.update({ca.OP_TWICE: "(STO_TWO*{0})", ca.OP_INV: "(STO_ONE/{0})"})
    names = "sin cos tan exp log sqrt fabs atan asin acos sinh cosh tanh".split()
    libm1 = {getattr(ca, f"OP_{f.upper()}"): f for f in names}
    libm2 = {ca.OP_POW: "pow", ca.OP_CONSTPOW: "pow", ca.OP_ATAN2: "atan2"}
    return binary, unary, libm1, libm2


def _body(fn) -> str | None:
    """The statements of ``fn`` on the lanes of ``sto_v2`` variables: inputs from the
    argument pointers ``p`` (first point) and ``q`` (second), outputs to ``r`` and ``s``;
    None where ``fn`` is not an SX function or has an operation not supported here."""
    import casadi as ca

    if not fn.is_a("SXFunction"):
        return None
    binary, unary, libm1, libm2 = _tables()
    lines, slots = [], set()
    for k in range(fn.n_instructions()):
        op, i, o = fn.instruction_id(k), fn.instruction_input(k), fn.instruction_output(k)
        if op == ca.OP_OUTPUT:
            lines.append(f"r[{o[0]}][{o[1]}]=a{i[0]}[0]; s[{o[0]}][{o[1]}]=a{i[0]}[1];")
            continue
        a = f"a{o[0]}="
        slots.add(o[0])
        if op == ca.OP_INPUT:
            lines.append(a + f"(sto_v2){{p[{i[0]}][{i[1]}], q[{i[0]}][{i[1]}]}};")
        elif op == ca.OP_CONST:
            c = fn.instruction_constant(k)
            if not math.isfinite(c):
                return None
            lines.append(a + f"(sto_v2){{{c.hex()}, {c.hex()}}};")  # exact: C99 hex
        elif op in binary:
            lines.append(a + binary[op].format(f"a{i[0]}", f"a{i[1]}") + ";")
        elif op in unary:
            lines.append(a + unary[op].format(f"a{i[0]}") + ";")
        elif op in libm1:
            f, x = libm1[op], f"a{i[0]}"
            lines.append(a + f"(sto_v2){{{f}({x}[0]), {f}({x}[1])}};")
        elif op in libm2:
            f, x, y = libm2[op], f"a{i[0]}", f"a{i[1]}"
            lines.append(a + f"(sto_v2){{{f}({x}[0], {y}[0]), {f}({x}[1], {y}[1])}};")
        else:
            return None
    decl = "  sto_v2 " + ", ".join(f"a{j}" for j in sorted(slots)) + ";\n" if slots else ""
    return decl + "".join(f"  {line}\n" for line in lines)


_HEAD = """#include <math.h>
typedef double sto_v2 __attribute__((vector_size(16)));
#define STO_TWO ((sto_v2){2., 2.})
#define STO_ONE ((sto_v2){1., 1.})
"""

# the loop of sto.core.codegen._WRAPPER over pairs of points (j, j + 1); an odd last
# point is evaluated in both lanes, its copy written to a spare row
_PAIRS = """
static void {name}_pair(const double** p, const double** q, double** r, double** s) {{
{body}}}

int {name}_many(long M, const double* X, const double* U, const double* H,
                const double* L, double* out) {{
  const double *p[4], *q[4];
  double *r[1], *s[1], spare[{nout}];
  long j, k;
  for (j = 0; j < M; j += 2) {{
    k = j + 1 < M ? j + 1 : j;
    p[0] = X + j * {n}; p[1] = U + j * {m}; p[2] = H + j; p[3] = L + j * {n};
    q[0] = X + k * {n}; q[1] = U + k * {m}; q[2] = H + k; q[3] = L + k * {n};
    r[0] = out + j * {nout}; s[0] = k > j ? out + k * {nout} : spare;
    {name}_pair(p, q, r, s);
  }}
  return 0;
}}
"""


def pair_source(fn, n: int, m: int) -> str | None:
    """C code of ``{name}_many``, the loop of :data:`sto.core.codegen._WRAPPER` (M
    independent points (X[j], U[j], H[j], L[j]) -> out[j]; n and m: the strides of X
    and U) for the CasADi function ``fn`` of at most four arguments and one result, two
    points per evaluation; None where :func:`_body` gives None (then CasADi's code)."""
    if fn.n_in() > 4 or fn.n_out() != 1:
        return None
    body = _body(fn)
    if body is None:
        return None
    return _HEAD + _PAIRS.format(name=fn.name(), body=body, n=n, m=m, nout=fn.size1_out(0))
