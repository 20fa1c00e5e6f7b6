"""The SOS level of :func:`.lyapunov.sos_level` for large models (the
position loop's 20-21 coordinates), built numerically: the polynomial's
coefficients come from truncated series (:mod:`.series`) and the Gram
matrix's coefficient matching is one sparse linear equality, instead of
``pydrake.symbolic`` expressions (which exhausted 24 GB at 20 coordinates).

The program is the same one, with a degree-0 multiplier lambda:

    maximise rho  s.t.  (y^T y) (y^T y - rho) + lambda 2 y^T g(y) = m(y)^T Q m(y),  Q >= 0,

in whitened coordinates y (V = y^T y), m(y) the monomials of degree 1 and 2.
"""

from __future__ import annotations

import itertools
import time
from typing import Callable, Dict, Tuple

import numpy as np

from .lyapunov import _solver_id, available_solvers, maximise_level
from .series import Basis, Series


def _monomials(n: int, degree: int):
    out = []
    for combo in itertools.combinations_with_replacement(range(n), degree):
        e = [0] * n
        for v in combo:
            e[v] += 1
        out.append(tuple(e))
    return out


def sos_level_gram(g_series, n: int, solver: str = "Clarabel") -> Tuple[float, float]:
    """(rho, solve time [s]) of the module's program; ``g_series`` the
    whitened vector field y_dot = g(y) as n :class:`~.series.Series` of
    order <= 3 in y."""
    import scipy.sparse as sp
    from pydrake.solvers import MathematicalProgram

    sid, ok = _solver_id(solver)
    if not ok:
        raise ValueError(f"solver {solver} is not available in this pydrake "
                         f"(available: {', '.join(available_solvers()) or 'none'})")
    t0 = time.perf_counter()
    gram = _monomials(n, 1) + _monomials(n, 2)
    N = len(gram)
    rows: Dict[Tuple[int, ...], int] = {}
    pair_row, pair_w = [], []
    for i in range(N):
        gi = gram[i]
        for j in range(i, N):
            gamma = tuple(a + b for a, b in zip(gi, gram[j]))
            r = rows.setdefault(gamma, len(rows))
            pair_row.append(r)
            pair_w.append(1.0 if i == j else 2.0)
    M = len(rows)
    # The polynomial's coefficients: c4 (no decision variable), c2 (times
    # -rho) and d (times lambda), per monomial row.
    c4, c2, d = np.zeros(M), np.zeros(M), np.zeros(M)
    for i in range(n):
        e = [0] * n
        e[i] = 2
        c2[rows[tuple(e)]] += 1.0
        e[i] = 4
        c4[rows[tuple(e)]] += 1.0
        for j in range(i + 1, n):
            e = [0] * n
            e[i] = e[j] = 2
            c4[rows[tuple(e)]] += 2.0
    for i, gi in enumerate(g_series):
        b = gi.basis
        for c, ex in zip(gi.c, b.exponents):
            if abs(c) < 1e-13 or ex.sum() == 0:
                continue
            e = list(ex)
            e[i] += 1
            r = rows.get(tuple(e))
            if r is None:
                raise ValueError("the vector field has terms above degree 3")
            d[r] += 2.0 * c
    prog = MathematicalProgram()
    Q = prog.NewSymmetricContinuousVariables(N, "Q")
    rho = prog.NewContinuousVariables(1, "rho")[0]
    lam = prog.NewContinuousVariables(1, "lambda")[0]
    prog.AddPositiveSemidefiniteConstraint(Q)
    upper = [Q[i, j] for i in range(N) for j in range(i, N)]
    P = len(upper)
    # sum_pairs w Q_ij + rho c2 - lambda d = c4, row by row.
    A = sp.coo_matrix((np.array(pair_w), (np.array(pair_row), np.arange(P))), shape=(M, P))
    extra = sp.csc_matrix(np.column_stack([c2, -d]))
    Aeq = sp.hstack([A.tocsc(), extra]).tocsc()
    prog.AddLinearEqualityConstraint(Aeq, c4.reshape(-1, 1), np.array(upper + [rho, lam]))
    return maximise_level(prog, rho, sid, t0)


def whitened_series(rates: Callable, S: np.ndarray, x_star: np.ndarray, order: int = 3):
    """g(y) = L^T f(x* + L^-T y) as series in y (S = L L^T), from
    ``rates(values)`` -> the model's n rates on scalars ``values`` (n)."""
    n = len(x_star)
    L = np.linalg.cholesky(S)
    Li = np.linalg.inv(L.T)
    basis = Basis(n, order)
    vals = []
    for i in range(n):
        c = np.zeros(basis.size)
        c[0] = x_star[i]
        c[1:1 + n] = Li[i]
        vals.append(Series(basis, c))
    f = rates(vals)
    out = []
    for i in range(n):
        acc = Series(basis, np.zeros(basis.size))
        for k in range(n):
            if L[k, i] != 0.0:
                acc = acc + f[k] * float(L[k, i])
        out.append(acc)
    return out
