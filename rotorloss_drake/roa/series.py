"""Truncated multivariate Taylor series: a scalar type for the plant's own
scalar-generic equations, whose arithmetic keeps every term up to a total
degree and drops the rest.

``pydrake.symbolic.TaylorExpand`` differentiates the whole expression tree
and takes minutes for the 20-coordinate position loop; running the same
equations on :class:`Series` gives the same Taylor coefficients (to
round-off) in about a second.  Used by :mod:`.position`.
"""

from __future__ import annotations

import itertools
import math
from typing import Dict, List, Sequence, Tuple

import numpy as np


class Basis:
    """The monomials of total degree <= ``order`` in ``n`` variables and the
    table of their truncated products."""

    def __init__(self, n: int, order: int):
        self.n, self.order = int(n), int(order)
        exps: List[Tuple[int, ...]] = []
        for d in range(order + 1):
            for combo in itertools.combinations_with_replacement(range(n), d):
                e = [0] * n
                for v in combo:
                    e[v] += 1
                exps.append(tuple(e))
        self.exponents = np.array(exps, dtype=int).reshape(-1, n)
        self.degree = self.exponents.sum(axis=1)
        index: Dict[Tuple[int, ...], int] = {e: i for i, e in enumerate(exps)}
        I, J, K = [], [], []
        for i, ei in enumerate(exps):
            for j, ej in enumerate(exps):
                if self.degree[i] + self.degree[j] > order:
                    continue
                I.append(i)
                J.append(j)
                K.append(index[tuple(a + b for a, b in zip(ei, ej))])
        self.I, self.J, self.K = (np.array(v, dtype=np.int64) for v in (I, J, K))
        self.size = len(exps)

    def variable(self, i: int, value: float = 0.0) -> "Series":
        """The series of coordinate i about ``value``."""
        c = np.zeros(self.size)
        c[0] = value
        c[1 + i] = 1.0
        return Series(self, c)

    def constant(self, value: float) -> "Series":
        c = np.zeros(self.size)
        c[0] = value
        return Series(self, c)


class Series:
    """A truncated Taylor series (module doc); supports +, -, *, / with
    floats and series, ``**`` with a small integer, :func:`sqrt`."""

    __slots__ = ("basis", "c")
    __array_priority__ = 100  # numpy scalars defer to our operators

    def __init__(self, basis: Basis, coefficients: np.ndarray):
        self.basis = basis
        self.c = coefficients

    # -- arithmetic ---------------------------------------------------------
    def _coef(self, other):
        if isinstance(other, Series):
            return other.c
        return None

    def __add__(self, other):
        oc = self._coef(other)
        if oc is None:
            c = self.c.copy()
            c[0] += float(other)
            return Series(self.basis, c)
        return Series(self.basis, self.c + oc)

    __radd__ = __add__

    def __neg__(self):
        return Series(self.basis, -self.c)

    def __sub__(self, other):
        return self + (-other)

    def __rsub__(self, other):
        return (-self) + other

    def __mul__(self, other):
        oc = self._coef(other)
        if oc is None:
            return Series(self.basis, self.c * float(other))
        b = self.basis
        out = np.bincount(b.K, weights=self.c[b.I] * oc[b.J], minlength=b.size)
        return Series(b, out)

    __rmul__ = __mul__

    def __truediv__(self, other):
        if isinstance(other, Series):
            return self * other.reciprocal()
        return Series(self.basis, self.c / float(other))

    def __rtruediv__(self, other):
        return self.reciprocal() * float(other)

    def __pow__(self, k):
        if int(k) != k or k < 0:
            raise ValueError(f"Series ** {k}: only non-negative integer powers")
        out = self.basis.constant(1.0)
        for _ in range(int(k)):
            out = out * self
        return out

    # -- functions of one series -------------------------------------------
    def compose(self, derivatives: Sequence[float]) -> "Series":
        """f(self) from f's derivatives f(c), f'(c), ... at the constant term
        c (as many as the order + 1)."""
        b = self.basis
        d = Series(b, self.c.copy())
        d.c[0] = 0.0
        out = b.constant(derivatives[0])
        power = b.constant(1.0)
        for k in range(1, b.order + 1):
            power = power * d
            out = out + power * (derivatives[k] / math.factorial(k))
        return out

    def reciprocal(self) -> "Series":
        c = float(self.c[0])
        if c == 0.0:
            raise ZeroDivisionError("Series: 1/x about x = 0")
        return self.compose([(-1) ** k * math.factorial(k) / c ** (k + 1)
                             for k in range(self.basis.order + 1)])

    def sqrt(self) -> "Series":
        c = float(self.c[0])
        if c <= 0.0:
            raise ValueError(f"Series: sqrt about {c:g} (must be > 0)")
        ders, coef = [], 1.0
        for k in range(self.basis.order + 1):
            ders.append(coef * c ** (0.5 - k))
            coef *= (0.5 - k)
        return self.compose(ders)

    # -- reading ------------------------------------------------------------
    @property
    def value(self) -> float:
        return float(self.c[0])

    def gradient(self) -> np.ndarray:
        return self.c[1:1 + self.basis.n].copy()


def sqrt(x):
    """sqrt of a float or a :class:`Series`."""
    if isinstance(x, Series):
        return x.sqrt()
    return math.sqrt(x)


def to_expression(s, x):
    """The series as a ``pydrake.symbolic`` polynomial Expression in the
    Variables ``x`` (terms below 1e-14 dropped)."""
    from pydrake.symbolic import Expression
    if not isinstance(s, Series):
        return Expression(float(s))
    b = s.basis
    out = Expression(0.0)
    for c, e in zip(s.c, b.exponents):
        if abs(c) < 1e-14:
            continue
        term = Expression(float(c))
        for v in np.flatnonzero(e):
            term = term * x[v] ** int(e[v])
        out = out + term
    return out


def monomials(basis: Basis, X: np.ndarray) -> np.ndarray:
    """The basis' monomials at states X (N, n) -> (N, size), one product
    per degree (each monomial is a lower one times a variable)."""
    if getattr(basis, "_parents", None) is None:
        index = {tuple(e): i for i, e in enumerate(basis.exponents)}
        steps = []
        for d in range(1, basis.order + 1):
            idx, par, var = [], [], []
            for i in np.flatnonzero(basis.degree == d):
                e = basis.exponents[i].copy()
                v = int(np.flatnonzero(e)[0])
                e[v] -= 1
                idx.append(i)
                par.append(index[tuple(e)])
                var.append(v)
            steps.append((np.array(idx), np.array(par), np.array(var)))
        basis._parents = steps
    X = np.atleast_2d(X)
    M = np.empty((X.shape[0], basis.size))
    M[:, 0] = 1.0
    for idx, par, var in basis._parents:
        M[:, idx] = M[:, par] * X[:, var]
    return M


def evaluate(series: Sequence[Series], X: np.ndarray) -> np.ndarray:
    """The series' polynomials at states X (N, n) -> (N, k)."""
    b = series[0].basis
    C = np.stack([s.c if isinstance(s, Series) else np.eye(1, b.size)[0] * s for s in series],
                 axis=1)
    return monomials(b, X) @ C
