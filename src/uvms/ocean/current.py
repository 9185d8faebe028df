"""Ocean currents: a constant or first-order Gauss–Markov current with a depth profile.

The current is the water's velocity in the world frame (z up), given at a reference
depth by a speed ``V``, a heading ``ψ`` (the direction the water flows *to*, from +x
towards +y) and an elevation ``α`` (angle above the horizontal plane, positive
upward)::

    v_c = V (cos α cos ψ,  cos α sin ψ,  sin α)        [m/s]

and at a world height ``z`` by ``profile_factor(pp, z) · v_c``.

- ``type = "constant"``: ``V``, ``ψ``, ``α`` are fixed.
- ``type = "gauss-markov"``: each of ``V``, ``ψ``, ``α`` follows its own first-order
  Gauss–Markov (Ornstein–Uhlenbeck) process ``ẋ + (x − m)/T = w`` (Fossen 2011, §8.3),
  advanced once per control period by its exact discretisation, and by default clamped
  into ``[min, max]`` after every step (Fossen's bounded "saturating integrator").

Depth profiles (``[current.profile]``): ``"uniform"`` (factor 1), ``"power"`` (the 1/7
power law between the sea bed and the reference depth) and ``"table"`` (linear
interpolation of listed factors).

Everything random is drawn before the loop from ``numpy.random.default_rng([seed,
0xC0FFEE])``, a sub-stream of the run's seed, so reruns are bitwise identical and no
other part's draws collide with these.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numba as nb
import numpy as np

from uvms.cache import numba_cache_depends_on
from uvms.errors import ConfigError
from uvms.validation import Range, Spec, check_choice, check_int, check_positive, type_name

__all__ = [
    "CURRENT_TYPES",
    "PROFILE_TYPES",
    "CURRENT_KEYS",
    "GAUSS_MARKOV_KEYS",
    "PROFILE_KEYS",
    "NOISE_STREAM",
    "CurrentProfile",
    "CurrentSpec",
    "current_vector",
    "state_series",
    "series",
    "memory_bytes",
    "profile_pack",
    "profile_factor",
]

# the cached code of this module's functions is kept in the uvms cache, named by content
numba_cache_depends_on(__file__, ())

#: ``current.type`` values.
CURRENT_TYPES = ("constant", "gauss-markov")
#: ``current.profile.type`` values.
PROFILE_TYPES = ("uniform", "power", "table")

#: Second word of the seed of this module's random sub-stream: ``default_rng([seed, NOISE_STREAM])``.
NOISE_STREAM = 0xC0FFEE

_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi

_SPEED = Range(low=0.0, high=10.0, unit="m/s", why="faster than any ocean current (tidal races reach ~5 m/s)")
_HEADING = Range(low=-_TWO_PI, high=_TWO_PI, unit="rad", why="one turn either way")
_ELEVATION = Range(low=-_HALF_PI, high=_HALF_PI, unit="rad", why="straight down to straight up")
_TIME_CONSTANT = Range(
    low=0.0, low_open=True, high=1e7, unit="s", why="a correlation time; 1e7 s is about four months"
)
_Z = Range(low=-12000.0, high=12000.0, unit="m", why="the deepest ocean trench is about 11 km deep")

#: Keys of ``[current]`` valid for every type (``profile`` is the sub-table).
CURRENT_KEYS: dict[str, Spec] = {
    "type": Spec("choice", choices=CURRENT_TYPES, doc="current model (required)"),
    "speed": Spec("number", _SPEED, default=0.5, doc="speed V at the reference depth (gauss-markov: mean)"),
    "heading": Spec("number", _HEADING, default=0.0, doc="direction the water flows to, from +x to +y"),
    "elevation": Spec("number", _ELEVATION, default=0.0, doc="angle above the horizontal, positive up"),
}

#: Keys of ``[current]`` valid only with ``type = "gauss-markov"``.
GAUSS_MARKOV_KEYS: dict[str, Spec] = {
    "speed_time_constant": Spec("number", _TIME_CONSTANT, default=60.0, doc="T = 1/μ of the speed"),
    "speed_std": Spec(
        "number", Range(low=0.0, high=10.0, unit="m/s"), default=0.05, doc="stationary std of the speed"
    ),
    "speed_min": Spec("number", _SPEED, default=0.0, doc="lower bound of the speed"),
    "speed_max": Spec("number", _SPEED, default=10.0, doc="upper bound of the speed"),
    "heading_time_constant": Spec("number", _TIME_CONSTANT, default=60.0, doc="T of the heading"),
    "heading_std": Spec(
        "number", Range(low=0.0, high=_TWO_PI, unit="rad"), default=0.0, doc="stationary std of the heading"
    ),
    "heading_min": Spec("number", _HEADING, default=-_TWO_PI, doc="lower bound of the heading"),
    "heading_max": Spec("number", _HEADING, default=_TWO_PI, doc="upper bound of the heading"),
    "elevation_time_constant": Spec("number", _TIME_CONSTANT, default=60.0, doc="T of the elevation"),
    "elevation_std": Spec(
        "number",
        Range(low=0.0, high=_HALF_PI, unit="rad"),
        default=0.0,
        doc="stationary std of the elevation",
    ),
    "elevation_min": Spec("number", _ELEVATION, default=-_HALF_PI, doc="lower bound of the elevation"),
    "elevation_max": Spec("number", _ELEVATION, default=_HALF_PI, doc="upper bound of the elevation"),
    "bounded": Spec("boolean", default=True, doc="clamp each state into [min, max] every step"),
}

#: Keys of ``[current.profile]``, per profile type (``type`` itself is valid for all).
PROFILE_KEYS: dict[str, dict[str, Spec]] = {
    "uniform": {},
    "power": {
        "exponent": Spec(
            "number",
            Range(low=0.0, low_open=True, high=1.0, why="1/7 is the classic law; 1 is linear"),
            default=1.0 / 7.0,
            doc="exponent of the power law",
        ),
        "z_ref": Spec("number", _Z, default=0.0, doc="world z of the reference depth"),
        "z_bed": Spec("number", _Z, default=-15.0, doc="world z of the sea bed"),
    },
    "table": {
        "depths": Spec("list", _Z, doc="world z values, strictly increasing (required)"),
        "factors": Spec(
            "list",
            Range(low=-10.0, high=10.0, why="negative: flow reversed, as in two-layer flows"),
            doc="factor at each depth (required)",
        ),
    },
}

#: Most entries of a profile table.
_TABLE_MAX = 10_000

#: Codes of the profile types in the packed array (its first entry).
_UNIFORM, _POWER, _TABLE = 0.0, 1.0, 2.0


@dataclasses.dataclass(frozen=True)
class CurrentProfile:
    """How the current varies with depth: ``v(z) = factor(z) · v_c``.

    Parameters
    ----------
    type : {"uniform", "power", "table"}
        The profile.
    exponent : float
        Power law exponent (``"power"``; 1/7 by default).
    z_ref, z_bed : float
        World z of the reference depth and of the sea bed [m] (``"power"``; ``z_bed < z_ref``).
    depths, factors : tuple of float
        World z values (strictly increasing) [m] and the factors there (``"table"``).
    """

    type: str = "uniform"
    exponent: float = 1.0 / 7.0
    z_ref: float = 0.0
    z_bed: float = -15.0
    depths: tuple[float, ...] = ()
    factors: tuple[float, ...] = ()

    @classmethod
    def from_config(cls, table: Mapping[str, Any], prefix: str = "current.profile") -> CurrentProfile:
        """Validate a ``[current.profile]`` table.

        Parameters
        ----------
        table : mapping
            The parsed table.
        prefix : str
            Dotted name of the table, for error messages.

        Returns
        -------
        CurrentProfile
        """
        if not isinstance(table, Mapping):
            raise ConfigError(prefix, f"must be a table, got {type_name(table)}")
        if "type" not in table:
            raise ConfigError(f"{prefix}.type", "missing", ", ".join(PROFILE_TYPES))
        kind = check_choice(f"{prefix}.type", table["type"], PROFILE_TYPES)
        specs = PROFILE_KEYS[kind]
        _refuse_unknown(table, ("type", *specs), prefix, f"with type = {kind!r}")
        if kind == "uniform":
            return cls(type=kind)
        if kind == "power":
            vals = {k: s.check(f"{prefix}.{k}", table.get(k, s.default)) for k, s in specs.items()}
            if not vals["z_bed"] < vals["z_ref"]:
                raise ConfigError(
                    f"{prefix}.z_bed",
                    f"must lie below z_ref = {vals['z_ref']:g} m, got {vals['z_bed']:g}",
                    f"[{_Z.low:g}, z_ref) m",
                )
            return cls(type=kind, exponent=vals["exponent"], z_ref=vals["z_ref"], z_bed=vals["z_bed"])
        lists = {}
        for key in ("depths", "factors"):
            if key not in table:
                raise ConfigError(f"{prefix}.{key}", "missing (required with type = 'table')")
            lists[key] = _check_list(f"{prefix}.{key}", table[key], specs[key].range)  # type: ignore[arg-type]
        depths, factors = lists["depths"], lists["factors"]
        if len(factors) != len(depths):
            raise ConfigError(
                f"{prefix}.factors",
                f"must have one entry per depth ({len(depths)}), got {len(factors)}",
            )
        for i in range(1, len(depths)):
            if not depths[i] > depths[i - 1]:
                raise ConfigError(
                    f"{prefix}.depths[{i}]",
                    f"must be greater than the entry before it ({depths[i - 1]:g}), got {depths[i]:g}",
                    "strictly increasing world z values",
                )
        return cls(type=kind, depths=depths, factors=factors)

    def to_dict(self) -> dict[str, Any]:
        """The resolved table (the keys of its type, with defaults).

        Returns
        -------
        dict
            TOML-serialisable: strings, floats and lists of floats.
        """
        out: dict[str, Any] = {"type": self.type}
        if self.type == "power":
            out.update(exponent=self.exponent, z_ref=self.z_ref, z_bed=self.z_bed)
        elif self.type == "table":
            out.update(depths=list(self.depths), factors=list(self.factors))
        return out


@dataclasses.dataclass(frozen=True)
class CurrentSpec:
    """A validated ``[current]`` table; build it with :meth:`from_config`.

    Parameters
    ----------
    type : {"constant", "gauss-markov"}
        The current model.
    speed : float
        ``V`` [m/s] at the reference depth; for ``"gauss-markov"`` the mean (default 0.5).
    heading : float
        ``ψ`` [rad], direction the water flows to, from +x towards +y; mean (default 0).
    elevation : float
        ``α`` [rad], angle above the horizontal plane, positive upward; mean (default 0).
    speed_time_constant, heading_time_constant, elevation_time_constant : float
        Correlation times ``T = 1/μ`` [s] of the three Gauss–Markov states (default 60).
    speed_std, heading_std, elevation_std : float
        Stationary standard deviations of the *unbounded* processes [m/s, rad, rad]
        (defaults 0.05, 0, 0).
    speed_min, speed_max, heading_min, heading_max, elevation_min, elevation_max : float
        Bounds of the states (defaults: the key ranges, [0, 10] m/s, [-2π, 2π], [-π/2, π/2]).
    bounded : bool
        Clamp every state into its bounds after each step (default ``True``); ``False``: the
        plain unbounded processes.
    profile : CurrentProfile
        The depth profile (default uniform).
    """

    type: str
    speed: float = 0.5
    heading: float = 0.0
    elevation: float = 0.0
    speed_time_constant: float = 60.0
    speed_std: float = 0.05
    speed_min: float = 0.0
    speed_max: float = 10.0
    heading_time_constant: float = 60.0
    heading_std: float = 0.0
    heading_min: float = -_TWO_PI
    heading_max: float = _TWO_PI
    elevation_time_constant: float = 60.0
    elevation_std: float = 0.0
    elevation_min: float = -_HALF_PI
    elevation_max: float = _HALF_PI
    bounded: bool = True
    profile: CurrentProfile = dataclasses.field(default_factory=CurrentProfile)

    @classmethod
    def from_config(cls, table: Mapping[str, Any], prefix: str = "current") -> CurrentSpec:
        """Validate a ``[current]`` table (with its optional ``profile`` sub-table).

        Parameters
        ----------
        table : mapping
            The parsed table.
        prefix : str
            Dotted name of the table, for error messages.

        Returns
        -------
        CurrentSpec

        Raises
        ------
        ConfigError
            Naming ``<prefix>.<key>`` and the allowed range, for a missing ``type``, an
            unknown key, a value out of range, ``min >= max`` or a mean outside its bounds.
        """
        if not isinstance(table, Mapping):
            raise ConfigError(prefix, f"must be a table, got {type_name(table)}")
        if "type" not in table:
            raise ConfigError(f"{prefix}.type", "missing", ", ".join(CURRENT_TYPES))
        kind = check_choice(f"{prefix}.type", table["type"], CURRENT_TYPES)
        specs = dict(CURRENT_KEYS)
        if kind == "gauss-markov":
            specs.update(GAUSS_MARKOV_KEYS)
        else:
            for key in table:
                if key in GAUSS_MARKOV_KEYS:
                    raise ConfigError(
                        f"{prefix}.{key}", "only valid with type = 'gauss-markov'", _key_list(specs)
                    )
        _refuse_unknown(table, (*specs, "profile"), prefix, f"with type = {kind!r}")
        vals: dict[str, Any] = {"type": kind}
        for key, spec in specs.items():
            if key == "type":
                continue
            value = table.get(key, spec.default)
            vals[key] = spec.check(f"{prefix}.{key}", value)
        if kind == "gauss-markov":
            for state in ("speed", "heading", "elevation"):
                _check_bounds(prefix, state, vals)
        profile = CurrentProfile.from_config(table.get("profile", {"type": "uniform"}), f"{prefix}.profile")
        return cls(profile=profile, **vals)

    def to_dict(self) -> dict[str, Any]:
        """The resolved table: the keys of its type with defaults filled in.

        Returns
        -------
        dict
            TOML-serialisable (strings, floats, a boolean, the ``profile`` sub-table);
            ``CurrentSpec.from_config(spec.to_dict()) == spec``.
        """
        keys = dict(CURRENT_KEYS)
        if self.type == "gauss-markov":
            keys.update(GAUSS_MARKOV_KEYS)
        out = {key: getattr(self, key) for key in keys}
        out["profile"] = self.profile.to_dict()
        return out

    def means(self) -> np.ndarray:
        """``(V, ψ, α)``: the constant values, or the Gauss–Markov means.

        Returns
        -------
        numpy.ndarray
            Shape ``(3,)`` [m/s, rad, rad].
        """
        return np.array([self.speed, self.heading, self.elevation])


def _key_list(specs: Mapping[str, Spec]) -> str:
    return ", ".join(sorted((*specs, "profile")))


def _refuse_unknown(table: Mapping[str, Any], allowed: tuple[str, ...], prefix: str, when: str) -> None:
    """Raise naming the first key of ``table`` not in ``allowed``."""
    for key in table:
        if key not in allowed:
            raise ConfigError(f"{prefix}.{key}", f"unknown key {when}", ", ".join(sorted(allowed)))


def _check_list(field: str, value: object, rng: Range) -> tuple[float, ...]:
    """A list of 2.._TABLE_MAX numbers, each in ``rng``."""
    if not isinstance(value, (list, tuple)):
        raise ConfigError(field, f"must be a list of numbers, got {type_name(value)} {value!r}")
    if not 2 <= len(value) <= _TABLE_MAX:
        raise ConfigError(field, f"must have 2 to {_TABLE_MAX} entries, got {len(value)}")
    return tuple(rng.check(f"{field}[{i}]", v) for i, v in enumerate(value))


def _check_bounds(prefix: str, state: str, vals: Mapping[str, Any]) -> None:
    """``<state>_min < <state>_max`` and the mean within them."""
    low, high, mean = vals[f"{state}_min"], vals[f"{state}_max"], vals[state]
    if not low < high:
        raise ConfigError(
            f"{prefix}.{state}_max", f"must be greater than {state}_min = {low:g}, got {high:g}", f"> {low:g}"
        )
    if not low <= mean <= high:
        raise ConfigError(
            f"{prefix}.{state}",
            f"the mean must lie within the bounds, got {mean:g}",
            f"[{state}_min, {state}_max] = [{low:g}, {high:g}]",
        )


def current_vector(speed: float, heading: float, elevation: float) -> np.ndarray:
    """The world-frame current ``V (cos α cos ψ, cos α sin ψ, sin α)``.

    Parameters
    ----------
    speed : float
        ``V`` [m/s].
    heading : float
        ``ψ`` [rad], from +x towards +y.
    elevation : float
        ``α`` [rad] above the horizontal plane.

    Returns
    -------
    numpy.ndarray
        Shape ``(3,)`` [m/s].
    """
    vector: np.ndarray = _vectors(np.array([[speed, heading, elevation]], dtype=np.float64))[0]
    return vector


def _vectors(states: np.ndarray) -> np.ndarray:
    """Rows ``(V, ψ, α)`` -> rows of world-frame current vectors."""
    speed, heading, elevation = states[:, 0], states[:, 1], states[:, 2]
    horizontal = speed * np.cos(elevation)
    return np.ascontiguousarray(
        np.stack(
            [horizontal * np.cos(heading), horizontal * np.sin(heading), speed * np.sin(elevation)], axis=1
        )
    )


@nb.njit(cache=True)
def _advance_gauss_markov(
    mean: np.ndarray,
    decay: np.ndarray,
    kick: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    bounded: bool,
    noise: np.ndarray,
    out: np.ndarray,
) -> None:
    """Fill ``out[k]`` (k = 0..nsteps) with the exact OU recursion, clamped when ``bounded``.

    ``x_{k+1} = m + decay (x_k - m) + kick n_k`` per column, ``x_0 = m``.
    """
    nstates = mean.shape[0]
    for j in range(nstates):
        out[0, j] = mean[j]
    for k in range(noise.shape[0]):
        for j in range(nstates):
            x = mean[j] + decay[j] * (out[k, j] - mean[j]) + kick[j] * noise[k, j]
            if bounded:
                # Fossen's saturating integrator: the state stops at a bound, it does not reflect
                x = min(max(x, low[j]), high[j])
            out[k + 1, j] = x


def _check_run(nsteps: object, L: object, seed: object) -> tuple[int, float, int]:
    return check_int("nsteps", nsteps, 0), check_positive("L", L, "s"), check_int("seed", seed, 0)


def state_series(spec: CurrentSpec, nsteps: int, L: float, seed: int) -> np.ndarray:
    """``(V, ψ, α)`` at the control samples ``t_k = k L``, ``k = 0..nsteps``.

    Parameters
    ----------
    spec : CurrentSpec
        The current.
    nsteps : int
        Number of control periods (>= 0).
    L : float
        Control period [s] (> 0).
    seed : int
        The run's seed (>= 0); the draws come from ``default_rng([seed, NOISE_STREAM])``.

    Returns
    -------
    numpy.ndarray
        Shape ``(nsteps + 1, 3)``, columns speed [m/s], heading [rad], elevation [rad].
        ``"constant"``: every row is the means.  ``"gauss-markov"``: row 0 is the means and
        ``x_{k+1} = m + e^{-L/T} (x_k - m) + σ sqrt(1 - e^{-2L/T}) n_k`` per column, with
        ``n = rng.standard_normal((nsteps, 3))`` (column j of ``n`` drives state j), each
        value clamped into ``[min, max]`` when ``spec.bounded``.
    """
    nsteps, L, seed = _check_run(nsteps, L, seed)
    mean = spec.means()
    if spec.type == "constant":
        return np.ascontiguousarray(np.broadcast_to(mean, (nsteps + 1, 3)))
    time_constant = np.array(
        [spec.speed_time_constant, spec.heading_time_constant, spec.elevation_time_constant]
    )
    std = np.array([spec.speed_std, spec.heading_std, spec.elevation_std])
    decay = np.exp(-L / time_constant)
    # -expm1 keeps the kick accurate when L << T (1 - e^{-2L/T} would lose digits)
    kick = std * np.sqrt(-np.expm1(-2.0 * L / time_constant))
    low = np.array([spec.speed_min, spec.heading_min, spec.elevation_min])
    high = np.array([spec.speed_max, spec.heading_max, spec.elevation_max])
    # all three columns are drawn even when a std is 0, so a state's draws do not depend on the others'
    noise = np.random.default_rng([seed, NOISE_STREAM]).standard_normal((nsteps, 3))
    out = np.empty((nsteps + 1, 3))
    _advance_gauss_markov(mean, decay, kick, low, high, bool(spec.bounded), noise, out)
    return out


def series(spec: CurrentSpec, nsteps: int, L: float, seed: int) -> np.ndarray:
    """The current vector at the reference depth at the control samples ``t_k = k L``.

    Parameters
    ----------
    spec : CurrentSpec
        The current.
    nsteps : int
        Number of control periods (>= 0).
    L : float
        Control period [s] (> 0).
    seed : int
        The run's seed (>= 0).

    Returns
    -------
    numpy.ndarray
        Shape ``(nsteps + 1, 3)``, float64, C-contiguous: row k is ``V_k (cos α_k cos ψ_k,
        cos α_k sin ψ_k, sin α_k)`` [m/s] in the world frame, with ``(V_k, ψ_k, α_k)`` from
        :func:`state_series`.  Multiply by :func:`profile_factor` for another depth.
    """
    return _vectors(state_series(spec, nsteps, L, seed))


def memory_bytes(nsteps: int) -> int:
    """Bytes of the array :func:`series` returns for ``nsteps`` control periods.

    Parameters
    ----------
    nsteps : int
        Number of control periods (>= 0).

    Returns
    -------
    int
        ``(nsteps + 1) · 3 · 8``.  While it runs, :func:`series` also holds the normal
        draws and the states (about twice as much again), freed on return.
    """
    return (check_int("nsteps", nsteps, 0) + 1) * 3 * 8


def profile_pack(spec: CurrentSpec | CurrentProfile) -> np.ndarray:
    """The depth profile as one float64 array for :func:`profile_factor`.

    Parameters
    ----------
    spec : CurrentSpec or CurrentProfile
        The current (its ``profile``) or the profile itself.

    Returns
    -------
    numpy.ndarray
        ``[code, exponent, z_ref, z_bed, m, depths (m entries), factors (m entries)]`` with
        code 0 uniform, 1 power, 2 table.
    """
    prof = spec.profile if isinstance(spec, CurrentSpec) else spec
    code = {"uniform": _UNIFORM, "power": _POWER, "table": _TABLE}[prof.type]
    head = [code, prof.exponent, prof.z_ref, prof.z_bed, float(len(prof.depths))]
    return np.ascontiguousarray(np.array([*head, *prof.depths, *prof.factors], dtype=np.float64))


@nb.njit(cache=True)
def profile_factor(pp: np.ndarray, z: float) -> float:
    """Factor of the reference-depth current at world height ``z``.

    Parameters
    ----------
    pp : numpy.ndarray
        :func:`profile_pack` of the current.
    z : float
        World z [m] (z up).

    Returns
    -------
    float
        Uniform: 1.  Power: 0 at or below ``z_bed``, ``((z - z_bed)/(z_ref - z_bed))^p``
        between, 1 at or above ``z_ref``.  Table: linear interpolation of the factors in
        the depths, the end factors beyond the ends.
    """
    code = pp[0]
    if code == 1.0:
        z_ref, z_bed = pp[2], pp[3]
        if z <= z_bed:
            return 0.0
        if z >= z_ref:
            return 1.0
        return float(((z - z_bed) / (z_ref - z_bed)) ** pp[1])
    if code == 2.0:
        m = int(pp[4])
        depths = pp[5 : 5 + m]
        factors = pp[5 + m : 5 + 2 * m]
        if z <= depths[0]:
            return float(factors[0])
        if z >= depths[m - 1]:
            return float(factors[m - 1])
        # bisection for the interval depths[lo] <= z < depths[hi]
        lo, hi = 0, m - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if depths[mid] <= z:
                lo = mid
            else:
                hi = mid
        w = (z - depths[lo]) / (depths[hi] - depths[lo])
        return float(factors[lo] + w * (factors[hi] - factors[lo]))
    return 1.0
