"""Membership-function terms of a fuzzy variable.

A :class:`Term` is a name, a kind and a tuple of parameters.  The kinds and the
meaning of their parameters (always in this order, whatever file format they
came from) are:

=================== =============================== =========================================
kind                parameters                      membership
=================== =============================== =========================================
``triangle``        ``a, b, c`` (a <= b <= c)       0 outside (a, c), 1 at b, linear between
``trapezoid``       ``a, b, c, d`` (a<=b<=c<=d)     0 outside (a, d), 1 on [b, c]
``gaussian``        ``mean, sigma`` (sigma > 0)     exp(-(x-mean)^2 / (2 sigma^2))
``gaussian2``       ``mean1, sigma1, mean2, sigma2`` left Gaussian below mean1, right above mean2
``bell``            ``center, width, slope``        1 / (1 + |(x-center)/width|^(2 slope))
``sigmoid``         ``center, slope``               1 / (1 + exp(-slope (x - center)))
``singleton``       ``value``                       1 at ``value``, 0 elsewhere
``piecewise_linear`` ``x1, y1, x2, y2, ...``        linear between vertices, end values outside
=================== =============================== =========================================

The formulas (including the values on vertical edges: a triangle with
``a == b`` is 1 at ``a``) follow MATLAB's ``trimf``/``trapmf``/``gaussmf``/
``gauss2mf``/``gbellmf``/``sigmf`` so that results can be compared with it.
The piecewise-linear term holds its end values outside its vertices, as
fuzzylite's ``Discrete`` term does.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from uvms.errors import ConfigError
from uvms.validation import check_real

#: Integer codes used in the compiled kernel, one per kind.
KIND_CODES: dict[str, int] = {
    "triangle": 0,
    "trapezoid": 1,
    "gaussian": 2,
    "gaussian2": 3,
    "bell": 4,
    "sigmoid": 5,
    "singleton": 6,
    "piecewise_linear": 7,
}

#: Number of parameters of each kind (``None``: variable, piecewise-linear).
N_PARAMS: dict[str, int | None] = {
    "triangle": 3,
    "trapezoid": 4,
    "gaussian": 2,
    "gaussian2": 4,
    "bell": 3,
    "sigmoid": 2,
    "singleton": 1,
    "piecewise_linear": None,
}

#: Kinds whose membership is piecewise linear (exact centroid is analytic).
LINEAR_KINDS = frozenset({"triangle", "trapezoid", "piecewise_linear"})

#: Largest magnitude of any shape parameter (as a variable's range ends, see
#: :data:`uvms.fuzzy.model.RANGE_MAX`): differences and squares stay finite in float64.
PARAM_MAX = 1e150
#: Smallest magnitude of a divisor parameter (Gaussian sigma, bell width): its square
#: must not underflow.
SCALE_MIN = 1e-150


@dataclass(frozen=True)
class Term:
    """A named membership function.

    Parameters
    ----------
    name : str
        The linguistic label, e.g. ``"NB"``; letters, digits and ``_`` only.
    kind : str
        One of ``KIND_CODES``.
    params : tuple of float
        Shape parameters in the order given in the module docstring.
    """

    name: str
    kind: str
    params: tuple[float, ...]

    def __post_init__(self) -> None:
        field = f"term {self.name!r}"
        if not isinstance(self.name, str) or not self.name.replace("_", "a").isalnum():
            raise ConfigError(f"{field}.name", "must be a non-empty identifier (letters, digits, _)")
        if self.kind not in KIND_CODES:
            raise ConfigError(f"{field}.kind", f"unknown kind {self.kind!r}", ", ".join(KIND_CODES))
        p = tuple(check_real(f"{field}.params[{i}]", v) for i, v in enumerate(self.params))
        object.__setattr__(self, "params", p)
        for i, v in enumerate(p):
            if abs(v) > PARAM_MAX:
                raise ConfigError(
                    f"{field}.params[{i}]", f"too large, got {v:g}", f"|value| <= {PARAM_MAX:g}"
                )
        need = N_PARAMS[self.kind]
        if need is not None and len(p) != need:
            raise ConfigError(f"{field}.params", f"{self.kind} needs {need} parameters, got {len(p)}")
        k = self.kind
        if k == "triangle" and not (p[0] <= p[1] <= p[2]):
            raise ConfigError(f"{field}.params", f"triangle needs a <= b <= c, got {p}")
        if k == "trapezoid" and not (p[0] <= p[1] <= p[2] <= p[3]):
            raise ConfigError(f"{field}.params", f"trapezoid needs a <= b <= c <= d, got {p}")
        if k == "gaussian" and p[1] <= 0:
            raise ConfigError(f"{field}.sigma", f"must be > 0, got {p[1]:g}")
        if k == "gaussian2" and (p[1] <= 0 or p[3] <= 0):
            raise ConfigError(f"{field}.sigma", f"both sigmas must be > 0, got {p[1]:g}, {p[3]:g}")
        if k == "bell" and (p[1] == 0 or p[2] <= 0):
            raise ConfigError(f"{field}.params", "bell needs width != 0 and slope > 0")
        scales = {"gaussian": (1,), "gaussian2": (1, 3), "bell": (1,)}.get(k, ())
        for i in scales:
            if abs(p[i]) < SCALE_MIN:
                name = "width" if k == "bell" else "sigma"
                raise ConfigError(f"{field}.{name}", f"too small, got {p[i]:g}", f"|{name}| >= {SCALE_MIN:g}")
        if k == "piecewise_linear":
            if len(p) < 4 or len(p) % 2:
                raise ConfigError(
                    f"{field}.params", "piecewise_linear needs x1, y1, x2, y2, ... (>= 2 vertices)"
                )
            xs, ys = p[0::2], p[1::2]
            if any(b < a for a, b in pairwise(xs)):
                raise ConfigError(f"{field}.params", "piecewise_linear vertices must have non-decreasing x")
            if any(y < 0 or y > 1 for y in ys):
                raise ConfigError(f"{field}.params", "piecewise_linear y values must lie in [0, 1]")

    # ------------------------------------------------------------------ shape
    @property
    def is_linear(self) -> bool:
        """True if the membership is piecewise linear (triangle, trapezoid, piecewise_linear)."""
        return self.kind in LINEAR_KINDS

    def vertices(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """Vertices ``(xs, ys)`` of a piecewise-linear term (empty for curved kinds)."""
        p = self.params
        if self.kind == "triangle":
            return (p[0], p[1], p[2]), (0.0, 1.0, 0.0)
        if self.kind == "trapezoid":
            return (p[0], p[1], p[2], p[3]), (0.0, 1.0, 1.0, 0.0)
        if self.kind == "piecewise_linear":
            return tuple(p[0::2]), tuple(p[1::2])
        return (), ()

    def centre(self) -> float:
        """Centre used by the centre-average defuzzifier (Eq. 32).

        The middle of the set where the membership is maximal (the peak of a
        triangle, the middle of a trapezoid's plateau, the mean of a Gaussian).
        For a sigmoid, which has no peak, the inflection point is used.
        """
        p = self.params
        k = self.kind
        if k == "triangle":
            return p[1]
        if k == "trapezoid":
            return 0.5 * (p[1] + p[2])
        if k in ("gaussian", "singleton"):
            return p[0]
        if k == "gaussian2":
            return 0.5 * (p[0] + p[2])
        if k in ("bell", "sigmoid"):
            return p[0]
        xs, ys = self.vertices()
        top = max(ys)
        at = [x for x, y in zip(xs, ys, strict=True) if y == top]
        return 0.5 * (min(at) + max(at))

    def __call__(self, x: np.ndarray | float) -> np.ndarray:
        """Membership of ``x`` (array or scalar), evaluated with NumPy."""
        return membership(self.kind, self.params, x)


def membership(kind: str, p: tuple[float, ...], x: np.ndarray | float) -> np.ndarray:
    """Evaluate a membership function with NumPy (used for plots and sampling).

    Parameters
    ----------
    kind : str
        Term kind.
    p : tuple of float
        Parameters.
    x : array_like
        Points.

    Returns
    -------
    numpy.ndarray
        Membership values in [0, 1], same shape as ``x``.
    """
    x = np.asarray(x, dtype=np.float64)
    if kind == "triangle":
        a, b, c = p
        y = np.zeros_like(x)
        if a != b:
            m = (a < x) & (x < b)
            y[m] = (x[m] - a) / (b - a)
        if b != c:
            m = (b < x) & (x < c)
            y[m] = (c - x[m]) / (c - b)
        y[x == b] = 1.0
        return y
    if kind == "trapezoid":
        a, b, c, d = p
        y1 = np.where(x >= b, 1.0, 0.0)
        if a != b:
            m = (a <= x) & (x < b)
            y1[m] = (x[m] - a) / (b - a)
        y2 = np.where(x <= c, 1.0, 0.0)
        if c != d:
            m = (c < x) & (x <= d)
            y2[m] = (d - x[m]) / (d - c)
        return np.minimum(y1, y2)
    if kind == "gaussian":
        mean, s = p
        return np.exp(-((x - mean) ** 2) / (2.0 * s * s))
    if kind == "gaussian2":
        m1, s1, m2, s2 = p
        left = np.where(x < m1, np.exp(-((x - m1) ** 2) / (2.0 * s1 * s1)), 1.0)
        right = np.where(x > m2, np.exp(-((x - m2) ** 2) / (2.0 * s2 * s2)), 1.0)
        return left * right
    if kind == "bell":
        c, w, s = p
        return 1.0 / (1.0 + np.abs((x - c) / w) ** (2.0 * s))
    if kind == "sigmoid":
        c, s = p
        return 1.0 / (1.0 + np.exp(-s * (x - c)))
    if kind == "singleton":
        return np.where(x == p[0], 1.0, 0.0)
    if kind == "piecewise_linear":
        xs, ys = np.asarray(p[0::2]), np.asarray(p[1::2])
        return _pwl_numpy(xs, ys, x)
    raise ConfigError("term.kind", f"unknown kind {kind!r}", ", ".join(KIND_CODES))


def _pwl_numpy(xs: np.ndarray, ys: np.ndarray, x: np.ndarray) -> np.ndarray:
    # Same convention as the kernel: on a vertical edge (repeated x) the
    # last vertex with that x wins, so the function is right-continuous.
    idx = np.searchsorted(xs, x, side="right")  # xs[idx-1] <= x < xs[idx]
    y = np.empty_like(x)
    lo = idx == 0
    hi = idx == len(xs)
    mid = ~(lo | hi)
    y[lo] = ys[0]
    y[hi] = ys[-1]
    i = idx[mid]
    x0, x1, y0, y1 = xs[i - 1], xs[i], ys[i - 1], ys[i]
    y[mid] = y0 + (y1 - y0) * (x[mid] - x0) / (x1 - x0)
    return y
