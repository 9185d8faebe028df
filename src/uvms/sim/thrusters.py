"""The ``"thrusters"`` actuator: thrust allocation, thruster dynamics and joint motors.

Once per control period (``thrusters_begin``, at the true state ``q_k``) the vehicle part
``τ_v`` of the commanded generalized force is allocated to the thrusters within
``[min_thrust, max_thrust]`` with ``G(q_k) = A(q_k)ᵀ B`` (``uvms.sim.allocation``), and the
thrust each thruster delivers over the period, through its deadband, dynamics and rate limit,
is tabulated at every RK4 stage offset ``s_j = j h/2``, ``h = L / substeps``
(:func:`uvms.sim.thruster_model.thrust_table`).

At every RK4 stage (:func:`thrusters_output`, at the stage's state ``q``) the vehicle
coordinates receive ``A(q)ᵀ B T(s)`` (``T(s)`` interpolated linearly between the stage
offsets: the thrusters turn with the vehicle), the arm's coordinates the joint motors' torque
(the command clipped to ``±max_torque``, through an optional first-order lag, exact), and any
other coordinate its command.

The recorded state entries (``Part.record_columns``): the thrust commands, the thrusts
delivered at the period start, ``saturated`` (1 when a command sits on a non-zero bound or the
allocation residual exceeds ``1e-6 (1 + ‖τ_v‖)``) and ``allocation_residual`` ``‖G T − τ_v‖``.
A command the thrusters cannot meet is saturation, recorded, never an error.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numba as nb
import numpy as np

from uvms.cache import numba_cache_depends_on
from uvms.errors import ConfigError
from uvms.model.chain import ChainSystem, Thruster
from uvms.model.kinematics import chain_of
from uvms.parts import BuildContext, Layout, check_keys
from uvms.sim.actuators import ACTUATORS, Actuator
from uvms.sim.allocation import (
    METHODS,
    allocate,
    allocation_matrix,
    make_workspace,
    uncontrollable_axes,
    vehicle_jacobian,
)
from uvms.sim.thruster_model import (
    DYNAMICS,
    I_METHOD,
    I_NARM,
    I_NPASS,
    I_NSTAGE,
    I_NT,
    I_NV,
    MAX_SUBSTEPS,
    R_HH,
    RK4_STEP,
    Geometry,
    rotor_speed,
    rotor_substeps,
    thrust_table,
)
from uvms.validation import Range, Spec, check_choice, check_vector, type_name

__all__ = ["Thrusters", "thrusters_begin", "thrusters_commit", "thrusters_output"]

#: Ranges of the keys (the key table and the validators read them).
RANGES = {
    "time_constant": Range(low=0.0, low_open=True, high=100.0, unit="s", why="thrust lag (first-order)"),
    "yoerger_alpha": Range(low=0.0, low_open=True, high=1e3, unit="1/rad", why="Yoerger's α"),
    "thrust_coefficient": Range(low=0.0, low_open=True, high=1e3, unit="N s^2/rad^2", why="T = C_t Ω|Ω|"),
    "rotor_inertia": Range(low=0.0, low_open=True, high=1e3, unit="kg m^2", why="motor, shaft, propeller"),
    "rotor_linear_damping": Range(low=0.0, high=1e6, unit="N m s/rad", why="Bessa's K_v1"),
    "rotor_quadratic_damping": Range(
        low=0.0, low_open=True, high=1e6, unit="N m s^2/rad^2", why="Bessa's K_v2"
    ),
    "max_thrust": Range(low=0.0, low_open=True, high=1e6, unit="N", why="forward thrust limit"),
    "min_thrust": Range(low=-1e6, high=0.0, unit="N", why="reverse thrust limit (0: one-way)"),
    "rate_limit": Range(low=0.0, high=1e9, unit="N/s", why="0: none"),
    "deadband": Range(low=0.0, high=1e6, unit="N"),
    "joints.max_torque": Range(low=0.0, low_open=True, high=1e6, unit="N m", why="joint motor limit"),
    "joints.time_constant": Range(low=0.0, high=100.0, unit="s", why="joint motor lag (0: none)"),
}
_PER_THRUSTER = ("max_thrust", "min_thrust")
_PER_JOINT = ("joints.max_torque", "joints.time_constant")
_FIELDS = {"joints.max_torque": "joint_max_torque", "joints.time_constant": "joint_time_constant"}
_EACH = {
    "max_thrust": "; or a list, one per thruster",
    "min_thrust": "; or a list, one per thruster",
    "joints.max_torque": "; or a list, one per arm coordinate (the joints sub-table)",
    "joints.time_constant": "; or a list, one per arm coordinate (the joints sub-table)",
}

# the cached code of this module's functions contains the functions they call from these
numba_cache_depends_on(__file__, ("uvms.sim.allocation", "uvms.sim.thruster_model"))


# -- compiled stages --------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def thrusters_begin(
    ap: tuple[Any, ...],
    as_: np.ndarray,
    k: int,
    t: float,
    L: float,
    q: np.ndarray,
    qd: np.ndarray,
    tau: np.ndarray,
) -> None:
    """Allocate ``τ_v`` at ``q_k`` and tabulate the period's delivered thrusts (module docstring).

    Parameters
    ----------
    ap : tuple
        :meth:`Thrusters.pack`.
    as_ : ndarray
        The state: ``[T_cmd (m), T(0) (m), saturated, residual, x_start (m), x_end (m),
        τ_arm (narm)]`` (:meth:`Thrusters.state_layout`).
    k : int
        Control sample.
    t : float
        Its time [s].
    L : float
        Control period [s].
    q, qd : ndarray (n,)
        True state at ``t``.
    tau : ndarray (n,)
        Commanded generalized force, held over the period.
    """
    ints, reals, vidx, vtype, vaxis, arm, passed, B, lo, hi, tmax, inv_tj, Rv, A, G, tv, table, ws = ap[:18]
    nv = ints[I_NV]
    m = ints[I_NT]
    if m == 0:
        return
    vehicle_jacobian(q, vidx, vtype, vaxis, Rv, A)
    allocation_matrix(A, B, G)
    tnorm = 0.0
    for i in range(nv):
        tv[i] = tau[vidx[i]]
        tnorm += tv[i] * tv[i]
    cmd = as_[0:m]
    res = allocate(ints[I_METHOD], G, tv, lo, hi, cmd, ws)
    sat = res > 1e-6 * (1.0 + math.sqrt(tnorm))
    for j in range(m):
        # a one-way thruster idling at its zero bound is not saturated
        if (cmd[j] >= hi[j] and hi[j] != 0.0) or (cmd[j] <= lo[j] and lo[j] != 0.0):
            sat = True
    as_[2 * m] = 1.0 if sat else 0.0
    as_[2 * m + 1] = res
    thrust_table(ints, reals, lo, hi, cmd, as_[2 * m + 2 : 3 * m + 2], as_[3 * m + 2 : 4 * m + 2], table)
    for j in range(m):
        as_[m + j] = table[0, j]
    _force_table(ap, as_, L, q, qd, tau)


@nb.njit(cache=True, inline="always")
def _force_table(
    ap: tuple[Any, ...], as_: np.ndarray, L: float, q: np.ndarray, qd: np.ndarray, tau: np.ndarray
) -> None:
    """The generalized force delivered at every RK4 stage offset of the period, ``F[j] = G(s_j) T(s_j)``.

    ``G`` is linear in ``s`` between ``G(q_k)`` and ``G(q_k + L q̇_k)``: the vehicle turns by
    ``|ω| L`` in a period, so the error is about ``(|ω| L)² / 8`` of the force, and a stage
    then reads one row of a table instead of recomputing the vehicle's attitude.  The joint
    motors' lag and the coordinates passed through are tabulated with it.
    """
    ints, reals, vidx, vtype, vaxis, arm, passed, B, _lo, _hi, tmax, inv_tj, Rv, A, G, _tv, table, _ws = ap[
        :18
    ]
    G1, qe, F = ap[18], ap[19], ap[20]
    nv = ints[I_NV]
    m = ints[I_NT]
    nst = ints[I_NSTAGE]
    hh = reals[R_HH]
    for i in range(q.shape[0]):
        qe[i] = q[i] + L * qd[i]
    vehicle_jacobian(qe, vidx, vtype, vaxis, Rv, A)
    allocation_matrix(A, B, G1)
    for j in range(nst):
        w = j * hh / L
        for i in range(nv):
            acc = 0.0
            for c in range(m):
                acc += (G[i, c] + w * (G1[i, c] - G[i, c])) * table[j, c]
            F[j, vidx[i]] = acc
        for i in range(ints[I_NPASS]):
            F[j, passed[i]] = tau[passed[i]]
        o = 4 * m + 2
        for i in range(ints[I_NARM]):
            c_ = min(max(tau[arm[i]], -tmax[i]), tmax[i])
            if inv_tj[i] > 0.0:
                c_ += (as_[o + i] - c_) * math.exp(-j * hh * inv_tj[i])
            F[j, arm[i]] = c_


@nb.njit(cache=True, inline="always")
def thrusters_output(
    ap: tuple[Any, ...],
    as_: np.ndarray,
    tau: np.ndarray,
    s: float,
    q: np.ndarray,
    qd: np.ndarray,
    out: np.ndarray,
) -> None:
    """Delivered generalized force at ``s`` into the period (the table of ``_force_table``).

    ``q`` and ``q̇`` are not read: the vehicle's attitude over the period is the
    interpolation of the table's allocation matrices.

    Parameters
    ----------
    ap : tuple
        :meth:`Thrusters.pack`.
    as_ : ndarray
        The state (``thrusters_begin``).
    tau : ndarray (n,)
        Commanded generalized force.
    s : float
        Time into the period [s].
    q, qd : ndarray (n,)
        The stage's state.
    out : ndarray (n,)
        Out: the generalized force on the plant.
    """
    # one row of the period's table (thrusters_begin) and the next: the stage reads three
    # arrays of ap, not the eighteen the allocation needs (each costs a reference count)
    ints, reals, F = ap[0], ap[1], ap[20]
    pos = s / reals[R_HH]
    i0 = min(max(int(math.floor(pos)), 0), ints[I_NSTAGE] - 2)
    frac = min(max(pos - i0, 0.0), 1.0)
    for c in range(out.shape[0]):
        out[c] = F[i0, c] + frac * (F[i0 + 1, c] - F[i0, c])


@nb.njit(cache=True, inline="always")
def thrusters_commit(ap: tuple[Any, ...], as_: np.ndarray, tau: np.ndarray, L: float) -> None:
    """The thrusters' and the joint motors' state at the period end.

    Parameters
    ----------
    ap : tuple
        :meth:`Thrusters.pack`.
    as_ : ndarray
        The state (``thrusters_begin``), updated.
    tau : ndarray (n,)
        Commanded generalized force.
    L : float
        Control period [s].
    """
    ints = ap[0]
    arm = ap[5]
    tmax = ap[10]
    inv_tj = ap[11]
    m = ints[I_NT]
    for j in range(m):
        as_[2 * m + 2 + j] = as_[3 * m + 2 + j]
    o = 4 * m + 2
    for i in range(ints[I_NARM]):
        c = min(max(tau[arm[i]], -tmax[i]), tmax[i])
        if inv_tj[i] > 0.0:
            c += (as_[o + i] - c) * math.exp(-L * inv_tj[i])
        as_[o + i] = c


# -- the part ---------------------------------------------------------------------------------
def _number_or_list(field: str, value: Any, rng: Range) -> float | tuple[float, ...]:
    """A number, or a non-empty list of numbers, each in ``rng`` (lengths are checked later)."""
    if isinstance(value, (list, tuple)):
        if not value:
            raise ConfigError(field, "is an empty list", f"a number or a list of numbers in {rng.allowed()}")
        vals = check_vector(field, list(value))
        return tuple(float(rng.check(f"{field}[{i}]", v)) for i, v in enumerate(vals))
    return float(rng.check(field, value))


def _each(value: float | tuple[float, ...], count: int, field: str, what: str) -> np.ndarray:
    """``value`` for each of ``count`` items; a list must have one entry per item."""
    if isinstance(value, tuple):
        if len(value) != count:
            raise ConfigError(
                field,
                f"has {len(value)} entries, the model has {count} {what}",
                f"a number or {count} numbers",
            )
        return np.asarray(value, dtype=np.float64)
    return np.full(count, float(value))


def _thruster_table(field: str, entries: Any) -> tuple[Thruster, ...]:
    if not isinstance(entries, list) or not entries:
        raise ConfigError(field, f"must be a non-empty array of tables, got {type_name(entries)}")
    out = []
    for i, e in enumerate(entries):
        f = f"{field}[{i}]"
        if not isinstance(e, Mapping):
            raise ConfigError(f, f"must be a table, got {type_name(e)}", "name, position, direction")
        check_keys(e, ("name", "position", "direction"), f)
        name = e.get("name", f"t{i + 1}")
        if not isinstance(name, str) or not name.strip():
            raise ConfigError(f"{f}.name", f"must be a non-empty string, got {name!r}")
        for key in ("position", "direction"):
            if key not in e:
                raise ConfigError(f"{f}.{key}", "is missing", "a list of 3 numbers")
        pos = check_vector(f"{f}.position", e["position"], 3)
        d = np.asarray(check_vector(f"{f}.direction", e["direction"], 3))
        norm = float(np.linalg.norm(d))
        if not norm > 0.0 or not math.isfinite(norm):
            raise ConfigError(f"{f}.direction", "is the zero vector", "a non-zero direction")
        out.append(Thruster(name, (pos[0], pos[1], pos[2]), tuple(float(x) for x in d / norm)))  # type: ignore[arg-type]
    names = [t.name for t in out]
    for i, nm in enumerate(names):
        if names.index(nm) != i:
            raise ConfigError(f"{field}[{i}].name", f"repeats {nm!r}", "a name per thruster")
    return tuple(out)


@ACTUATORS.register
@dataclasses.dataclass(frozen=True)
class Thrusters(Actuator):
    """Thrusters with allocation and dynamics on the vehicle, joint motors on the arm.

    Parameters
    ----------
    allocation : {"bounded-lsq", "pseudo-inverse"}
        How thrust commands are found (``uvms.sim.allocation``).
    dynamics : {"none", "first-order", "yoerger", "bessa"}
        Thruster dynamics (module docstring).
    time_constant : float
        First-order thrust lag [s].
    yoerger_alpha : float
        Yoerger's ``α`` [1/rad].
    thrust_coefficient : float
        ``C_t`` of ``T = C_t Ω|Ω|`` [N s²/rad²] (the rotor models).
    rotor_inertia, rotor_linear_damping, rotor_quadratic_damping : float
        Bessa's ``J`` [kg m²], ``K_v1`` [N m s/rad], ``K_v2`` [N m s²/rad²].
    max_thrust, min_thrust : float or tuple of float
        Thrust bounds [N], one for every thruster or one each.
    rate_limit : float
        Bound on ``|Ṫ|`` [N/s]; 0: none.
    deadband : float
        Commands below it in magnitude give no thrust [N].
    thrusters : tuple of Thruster
        Geometry; empty: the model's (its vehicle file's ``[thrusters]``).
    joints : bool
        Whether the arm's coordinates have joint motors (``[actuator.joints]``); otherwise their
        commands pass unchanged.
    joint_max_torque, joint_time_constant : float or tuple of float
        Joint motor torque limit [N m] and lag [s] (0: none), one or one per arm coordinate.
    prefix : str
        Dotted table name for error messages.
    """

    type_name: ClassVar[str] = "thrusters"
    special_keys: ClassVar[tuple[str, ...]] = tuple(RANGES.keys()) + ("allocation", "dynamics")
    special_defaults: ClassVar[dict[str, Any]] = {
        "allocation": "bounded-lsq",
        "dynamics": "first-order",
        "time_constant": 0.1,
        "yoerger_alpha": 0.013,
        "thrust_coefficient": 3.6e-4,
        "rotor_inertia": 1e-4,
        "rotor_linear_damping": 2e-4,
        "rotor_quadratic_damping": 1.3e-6,
        "max_thrust": 50.0,
        "min_thrust": -40.0,
        "rate_limit": 0.0,
        "deadband": 0.0,
        "joints.max_torque": 20.0,
        "joints.time_constant": 0.0,
    }
    special_specs: ClassVar[dict[str, Spec]] = {
        "allocation": Spec("choice", choices=tuple(METHODS), doc="thrust allocation"),
        "dynamics": Spec("choice", choices=tuple(DYNAMICS), doc="thruster dynamics"),
        **{
            k: Spec("number", r, doc=f"{r.why}{_EACH.get(k, '')}" if r.why else _EACH.get(k, "")[2:])
            for k, r in RANGES.items()
        },
    }
    begin: ClassVar[Any] = thrusters_begin
    output: ClassVar[Any] = thrusters_output
    commit: ClassVar[Any] = thrusters_commit

    allocation: str = "bounded-lsq"
    dynamics: str = "first-order"
    time_constant: float = 0.1
    yoerger_alpha: float = 0.013
    thrust_coefficient: float = 3.6e-4
    rotor_inertia: float = 1e-4
    rotor_linear_damping: float = 2e-4
    rotor_quadratic_damping: float = 1.3e-6
    max_thrust: float | tuple[float, ...] = 50.0
    min_thrust: float | tuple[float, ...] = -40.0
    rate_limit: float = 0.0
    deadband: float = 0.0
    thrusters: tuple[Thruster, ...] = ()
    joints: bool = False
    joint_max_torque: float | tuple[float, ...] = 20.0
    joint_time_constant: float | tuple[float, ...] = 0.0
    prefix: str = dataclasses.field(default="actuator", compare=False)

    def __post_init__(self) -> None:
        p = self.prefix
        check_choice(f"{p}.allocation", self.allocation, tuple(METHODS))
        check_choice(f"{p}.dynamics", self.dynamics, tuple(DYNAMICS))
        for key, rng in RANGES.items():
            attr = _FIELDS.get(key, key)
            value = _number_or_list(f"{p}.{key}", getattr(self, attr), rng)
            if isinstance(value, tuple) and key not in _PER_THRUSTER + _PER_JOINT:
                raise ConfigError(f"{p}.{key}", "must be a number, got a list", rng.allowed())
            object.__setattr__(self, attr, value)

    # -- scenario table ---------------------------------------------------------------------
    @classmethod
    def resolve(cls, cfg: Mapping[str, Any], n: int, prefix: str) -> dict[str, Any]:
        """Check an ``[actuator]`` table of type ``thrusters``; return it with defaults filled in.

        ``[[<prefix>.thruster]]`` and ``[<prefix>.joints]`` stay absent when not given (the
        model's thrusters; arm commands passed unchanged).

        Parameters
        ----------
        cfg : mapping
            The table.
        n : int
            Number of coordinates.
        prefix : str
            Dotted table name.

        Returns
        -------
        dict
        """
        top = tuple(k for k in cls.keys if not k.startswith("joints."))
        check_keys(cfg, ("type", *top, "thruster", "joints"), prefix)
        out: dict[str, Any] = {"type": cls.type_name}
        for key in top:
            value = cfg.get(key, cls.defaults[key])
            out[key] = list(value) if isinstance(value, (list, tuple)) else value
        if "thruster" in cfg:
            thr = _thruster_table(f"{prefix}.thruster", cfg["thruster"])
            out["thruster"] = [
                {"name": t.name, "position": list(t.position), "direction": list(t.direction)} for t in thr
            ]
        if "joints" in cfg:
            joints = cfg["joints"]
            if not isinstance(joints, Mapping):
                raise ConfigError(f"{prefix}.joints", f"must be a table, got {type_name(joints)}")
            check_keys(joints, ("max_torque", "time_constant"), f"{prefix}.joints")
            out["joints"] = {}
            for key in ("max_torque", "time_constant"):
                value = joints.get(key, cls.defaults[f"joints.{key}"])
                out["joints"][key] = list(value) if isinstance(value, (list, tuple)) else value
        cls.from_config(out, n, prefix)  # validates every value, names the key
        return out

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], n: int, prefix: str) -> Thrusters:
        """Build the part from its (resolved) table.

        Parameters
        ----------
        cfg : mapping
            The table (:meth:`resolve`'s output, or a raw one).
        n : int
            Number of coordinates.
        prefix : str
            Dotted table name for error messages.

        Returns
        -------
        Thrusters
        """
        top = tuple(k for k in cls.keys if not k.startswith("joints."))
        check_keys(cfg, ("type", *top, "thruster", "joints"), prefix)
        kw: dict[str, Any] = {key: cfg.get(key, cls.defaults[key]) for key in top}
        if "thruster" in cfg:
            kw["thrusters"] = _thruster_table(f"{prefix}.thruster", cfg["thruster"])
        joints = cfg.get("joints")
        if joints is not None:
            if not isinstance(joints, Mapping):
                raise ConfigError(f"{prefix}.joints", f"must be a table, got {type_name(joints)}")
            check_keys(joints, ("max_torque", "time_constant"), f"{prefix}.joints")
            kw["joints"] = True
            for key in ("max_torque", "time_constant"):
                kw[_FIELDS[f"joints.{key}"]] = joints.get(key, cls.defaults[f"joints.{key}"])
        return cls(**kw, prefix=prefix)

    # -- the model ----------------------------------------------------------------------------
    def geometry(self, model: Any) -> Geometry:
        """The thrusters and coordinate roles for ``model`` (no checks; see :meth:`check_setup`).

        Parameters
        ----------
        model : Model
            The plant's model.

        Returns
        -------
        Geometry
        """
        chain: ChainSystem = chain_of(model)
        names = list(model.names)
        vehicle = []
        for c, joint, axis in chain.vehicle:
            if c not in names:  # pragma: no cover - a model whose chain names differ
                raise ConfigError(f"{self.prefix}.thruster", f"vehicle coordinate {c!r} is not in the model")
            a = np.asarray(axis, dtype=float)
            a = a / np.linalg.norm(a)
            vehicle.append((names.index(c), joint, (float(a[0]), float(a[1]), float(a[2]))))
        vset = {v[0] for v in vehicle}
        arm_names = set(chain.coordinates) - {c for c, _, _ in chain.vehicle}
        arm = tuple(i for i, c in enumerate(names) if c in arm_names and i not in vset) if self.joints else ()
        passed = tuple(i for i in range(len(names)) if i not in vset and i not in arm)
        thrusters = self.thrusters or tuple(chain.thrusters)
        if not vehicle:
            thrusters = ()
        return Geometry(thrusters, tuple(vehicle), arm, passed)

    def check_setup(self, model: Any, L: float, duration: float, prefix: str) -> None:
        """Check the part against the model: list lengths, the thrusters' span, the rotor's speed.

        Parameters
        ----------
        model : Model
            The plant's model.
        L : float
            Control period [s].
        duration : float
            Simulated time [s].
        prefix : str
            Dotted table name for error messages.

        Raises
        ------
        ConfigError
            ``<prefix>.max_thrust`` (or another list) of the wrong length; ``<prefix>.thruster``
            when the model has no thrusters and none is given, or when they cannot span the
            vehicle's coordinates (naming them); a rotor parameter when its dynamics are too fast
            for the control period.
        """
        self._checked_geometry(model, L, prefix)

    def _checked_geometry(self, model: Any, L: float, prefix: str) -> Geometry:
        geo = self.geometry(model)
        m, narm = len(geo.thrusters), len(geo.arm)
        # the lists first: a list's length is this key's error whatever the geometry
        lo = _each(self.min_thrust, m, f"{prefix}.min_thrust", "thrusters")
        hi = _each(self.max_thrust, m, f"{prefix}.max_thrust", "thrusters")
        if self.joints:
            _each(self.joint_max_torque, narm, f"{prefix}.joints.max_torque", "arm coordinates")
            _each(self.joint_time_constant, narm, f"{prefix}.joints.time_constant", "arm coordinates")
        if geo.vehicle and m == 0:
            raise ConfigError(
                f"{prefix}.thruster",
                "the model has no thrusters (its vehicle file has no [thrusters]) and none is given",
                f"[[{prefix}.thruster]] tables (name, position, direction)",
            )
        for j in range(m):
            if not lo[j] < hi[j]:
                raise ConfigError(
                    f"{prefix}.min_thrust",
                    f"{lo[j]:g} is not below max_thrust {hi[j]:g} ({geo.thrusters[j].name})",
                )
        if m:
            G = geo.allocation_matrix(np.zeros(len(model.names)))
            names = [model.names[v[0]] for v in geo.vehicle]
            axes = uncontrollable_axes(G, names)
            if axes:
                raise ConfigError(
                    f"{prefix}.thruster",
                    f"thrusters cannot span the controlled axes: {', '.join(axes)}",
                    "thrusters whose wrenches span every vehicle coordinate",
                )
            fastest = self._rotor_speed(float(np.max(np.maximum(np.abs(lo), np.abs(hi)))))
            if fastest * 0.5 * L / RK4_STEP > MAX_SUBSTEPS:
                key = "yoerger_alpha" if self.dynamics == "yoerger" else "rotor_inertia"
                raise ConfigError(
                    f"{prefix}.{key}",
                    f"the rotor's time constant {1.0 / fastest:.3g} s is too short for the control period"
                    f" {L:g} s",
                    f"a time constant of at least {0.5 * L / (RK4_STEP * MAX_SUBSTEPS):.3g} s",
                )
        return geo

    def _rotor_speed(self, thrust: float) -> float:
        """:func:`uvms.sim.thruster_model.rotor_speed` of this part's rotor up to ``thrust``."""
        keys = ("yoerger_alpha", "thrust_coefficient", "rotor_inertia", "rotor_linear_damping")
        params = {k: float(getattr(self, k)) for k in (*keys, "rotor_quadratic_damping")}
        return rotor_speed(self.dynamics, thrust, params)

    # -- run --------------------------------------------------------------------------------
    def state_layout(self, ctx: BuildContext) -> Layout:
        """The blocks of the discrete state for the run ``ctx`` (the recorded ones first).

        Parameters
        ----------
        ctx : BuildContext
            The run (its ``model`` gives the thrusters).

        Returns
        -------
        Layout
        """
        geo = self.geometry(self._model(ctx))
        m = len(geo.thrusters)
        return Layout(
            thrust_command=m,
            thrust=m,
            saturated=1,
            allocation_residual=1,
            start=m,
            end=m,
            joint_torque=len(geo.arm),
        )

    def initial_state(self, ctx: BuildContext) -> np.ndarray:
        """Zeros: no thrust, rotors at rest, no joint torque (never empty).

        Parameters
        ----------
        ctx : BuildContext
            The run.

        Returns
        -------
        numpy.ndarray
        """
        return np.zeros(max(1, self.state_layout(ctx).size(ctx.n)))

    def record_columns(self, ctx: BuildContext) -> tuple[str, ...]:
        """``thrust_command.<name>``, ``thrust.<name>`` per thruster, ``saturated``, ``allocation_residual``.

        Parameters
        ----------
        ctx : BuildContext
            The run.

        Returns
        -------
        tuple of str
        """
        names = [t.name for t in self.geometry(self._model(ctx)).thrusters]
        if not names:
            return ()
        return (
            *(f"thrust_command.{nm}" for nm in names),
            *(f"thrust.{nm}" for nm in names),
            "saturated",
            "allocation_residual",
        )

    def _model(self, ctx: BuildContext) -> Any:
        if ctx.model is None:
            raise ConfigError(f"{self.prefix}.type", "thrusters need the plant's model (BuildContext.model)")
        return ctx.model

    def pack(self, ctx: BuildContext) -> tuple[Any, ...]:
        """The packed parameters and scratch arrays (see ``thrusters_begin``).

        Parameters
        ----------
        ctx : BuildContext
            The run.

        Returns
        -------
        tuple
        """
        model = self._model(ctx)
        geo = self._checked_geometry(model, ctx.L, self.prefix)
        m, nv, narm = len(geo.thrusters), len(geo.vehicle), len(geo.arm)
        substeps = max(int(ctx.substeps), 1)
        hh = 0.5 * ctx.L / substeps
        lo = _each(self.min_thrust, m, f"{self.prefix}.min_thrust", "thrusters")
        hi = _each(self.max_thrust, m, f"{self.prefix}.max_thrust", "thrusters")
        fastest = self._rotor_speed(float(np.max(np.maximum(np.abs(lo), np.abs(hi))))) if m else 0.0
        nsub = rotor_substeps(fastest, hh)
        ints = np.array(
            [
                nv,
                m,
                narm,
                len(geo.passed),
                2 * substeps + 1,
                DYNAMICS[self.dynamics],
                METHODS[self.allocation],
                nsub,
            ],
            dtype=np.int64,
        )
        reals = np.array(
            [
                hh,
                self.time_constant,
                self.rate_limit,
                self.deadband,
                self.yoerger_alpha,
                self.thrust_coefficient,
                self.rotor_inertia,
                self.rotor_linear_damping,
                self.rotor_quadratic_damping,
            ],
            dtype=np.float64,
        )
        vidx, vtype, vaxis = geo.packed_vehicle()
        if self.joints:
            tmax = _each(self.joint_max_torque, narm, f"{self.prefix}.joints.max_torque", "arm coordinates")
            tj = _each(
                self.joint_time_constant, narm, f"{self.prefix}.joints.time_constant", "arm coordinates"
            )
        else:
            tmax, tj = np.zeros(0), np.zeros(0)
        inv_tj = np.divide(1.0, tj, out=np.zeros_like(tj), where=tj > 0)
        nv1, m1 = max(nv, 1), max(m, 1)
        return (
            ints,
            reals,
            vidx if nv else np.zeros(1, dtype=np.int64),
            vtype if nv else np.zeros(1, dtype=np.int64),
            vaxis if nv else np.zeros((1, 3)),
            np.array(geo.arm, dtype=np.int64),
            np.array(geo.passed, dtype=np.int64),
            np.ascontiguousarray(geo.wrenches()) if m else np.zeros((6, 1)),
            np.ascontiguousarray(lo) if m else np.zeros(1),
            np.ascontiguousarray(hi) if m else np.zeros(1),
            np.ascontiguousarray(tmax),
            np.ascontiguousarray(inv_tj),
            np.zeros((nv1, 3, 3)),  # scratch: the vehicle joints' rotations
            np.zeros((6, nv1)),  # scratch: A(q)
            np.zeros((nv1, m1)),  # scratch: G(q)
            np.zeros(nv1),  # scratch: τ_v
            np.zeros((2 * substeps + 1, m1)),  # the period's delivered thrusts
            make_workspace(nv, m),
            np.zeros((nv1, m1)),  # scratch: G at the period's predicted end
            np.zeros(ctx.n),  # scratch: the predicted end state
            np.zeros((2 * substeps + 1, ctx.n)),  # the delivered generalized force per stage
        )
