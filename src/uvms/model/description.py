"""Description of a UVMS: spherical vehicle + DH manipulator + mount + active coordinates.

These frozen dataclasses validate every value on construction and split it in
two: the *structure* (which coordinates are active, the DH angles ``α`` and
offsets ``θ0``, the mount direction, the switches) that changes the symbolic
derivation and keys the disk cache, and the *runtime* values (masses, lengths,
diameters, hydrodynamic coefficients, ``ρ``, ``g``) that fill the parameter
vector ``p`` and can change without re-deriving anything.

Conventions (ours, see docs/model.md): world frame with z **up**, gravity
``−g ẑ``; vehicle coordinates ``x, y, z`` (centre of the sphere, world frame)
and Z-Y-X Euler angles ``yaw, pitch, roll`` (the paper's ``q_z, q_y, q_x``,
Eq. 7), ``R = Rz(yaw) Ry(pitch) Rx(roll)``; revolute joints with standard DH
``A = Rz(θ) Tz(d) Tx(a) Rx(α)``, ``θ = q + θ0``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from uvms.errors import ConfigError
from uvms.validation import (
    Range,
    Spec,
    check_choice,
    check_real,
    check_vector,
)

VEHICLE_COORDINATES = ("x", "y", "z", "yaw", "pitch", "roll")
ENERGY_CHOICES = ("exact", "literal")
RESTORING_CHOICES = ("full", "paper")
#: Vehicle orientation conventions: rotation axes and the coordinate of each, outer first.
EULER_AXES = {"zyx": "zyx", "zxy": "zxy"}
EULER_COORDS = {"zyx": ("yaw", "pitch", "roll"), "zxy": ("yaw", "roll", "pitch")}


#: Physical ranges of the model parameters (docs/model.md, "Parameter ranges").  Upper
#: bounds keep every entry of M, C, D, h far from overflow; below them a parameter set
#: can still make M(q) numerically singular, which the analysis reports.
MAX_MASS = 1e7  # kg: masses, translational added mass
MAX_LENGTH = 1e3  # m: radii, DH lengths |a|, |d|, diameters
MAX_INERTIA = 1e13  # kg m^2: inertias, rotational added mass
MAX_VOLUME = 1e10  # m^3: displaced volume
MAX_DRAG = 1e9  # quadratic/linear drag coefficients (d_t, d1, d2, F_i)
MAX_CD = 100.0  # cross-flow drag coefficient c_d (dimensionless)
MAX_RHO = 2e4  # kg/m^3: water density (0 = in vacuo)
MAX_G = 100.0  # m/s^2: gravity
#: Gauss–Legendre points per link for the strip drag.
GAUSS_POINTS = Range(kind="int", low=1, high=20, why="quadrature points per link")
#: Smallest singular value of the arm's rotation constraints (dimensionless, see
#: ``spinning_joints``) below which a rod counts as lying along its joint axis.
AXIS_TOL = 1e-6


def _set(obj: Any, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)


def physical(high: float, unit: str = "", *, positive: bool = True) -> Range:
    """The range ``(0, high]`` (or ``[0, high]``) of a physical parameter.

    Parameters
    ----------
    high : float
        Upper bound (one of the ``MAX_*`` constants of this module).
    unit : str
        Unit shown in messages and the key table.
    positive : bool
        ``True``: ``value > 0``; ``False``: ``value >= 0``.

    Returns
    -------
    Range
    """
    # Why these bounds: docs/model.md, "Parameter ranges" (the key table links there).
    return Range(low=0.0, low_open=positive, high=high, unit=unit)


def check_physical(field: str, value: object, high: float, unit: str = "", *, positive: bool = True) -> float:
    """Check ``0 < value <= high`` (or ``0 <= value <= high``) and return it as a float.

    The message gives the whole range, e.g. ``m_l: out of range, got 1e+308 (allowed:
    (0, 1e+07] kg)``.

    Parameters
    ----------
    field : str
        Dotted name for the error message (``vehicle.mass``).
    value : object
        A number (a boolean or a string is refused).
    high : float
        Upper bound (one of the ``MAX_*`` constants of this module).
    unit : str
        Unit shown in the error message.
    positive : bool
        ``True``: ``value > 0``; ``False``: ``value >= 0``.

    Returns
    -------
    float
    """
    return physical(high, unit, positive=positive).check(field, value)  # type: ignore[no-any-return]


def check_fields(obj: Any, ranges: Mapping[str, Range | tuple[Range, ...]]) -> None:
    """Check (and normalise to float) the fields of a frozen parameter dataclass.

    Parameters
    ----------
    obj : dataclass instance
        Its fields named in ``ranges``; a field that is ``None`` (computed) is skipped.
    ranges : mapping
        Field -> its :class:`Range`, or a tuple of ranges for a vector field.
    """
    for name, rng in ranges.items():
        value = getattr(obj, name)
        if value is None:
            continue
        if isinstance(rng, tuple):
            _set(obj, name, Spec("list", rng).check(name, value))
        else:
            _set(obj, name, rng.check(name, value))


def check_physical_vector(
    field: str, value: object, highs: tuple[float, ...], units: tuple[str, ...]
) -> tuple[float, ...]:
    """Check a vector of non-negative values, entry ``i`` in ``[0, highs[i]]``.

    Parameters
    ----------
    field : str
        Name used in the error message (entries are ``field[i]``).
    value : object
        A sequence of ``len(highs)`` numbers.
    highs : tuple of float
        Upper bound of each entry.
    units : tuple of str
        Unit of each entry.

    Returns
    -------
    tuple of float
    """
    v = check_vector(field, value, len(highs), nonnegative=True)
    return tuple(
        check_physical(f"{field}[{i}]", x, hi, u, positive=False)
        for i, (x, hi, u) in enumerate(zip(v, highs, units, strict=True))
    )


@dataclasses.dataclass(frozen=True)
class Vehicle:
    """Spherical vehicle (paper Section 2, Eq. 3–5, 11, 13).

    Parameters
    ----------
    mass : float
        ``m_v`` [kg] (Table 3: 100).
    radius : float
        ``l_v`` [m], the sphere's radius (Table 3: 1).
    inertia : tuple of float or None
        ``(I_x, I_y, I_z)`` about the body axes [kg m²]; ``None``: Eq. 3,
        ``(8/15) π ρ l_v⁵`` each.
    volume : float or None
        Displaced volume ``V_v`` [m³]; ``None``: ``(4/3) π l_v³``.
    added_mass : tuple of float or None
        Diagonal ``M_Av`` on (surge, sway, heave, roll-x, pitch-y, yaw-z
        rates) [kg, kg, kg, kg m², kg m², kg m²]; ``None``: Eq. 5,
        ``(⅔πρl_v³,)*3 + (0, 0, 0)``.
    d_t : float
        Translational quadratic drag coefficient of Eq. 11 [kg/m] (ours: 5).
    d1 : float
        Rotational quadratic drag coefficient of Eq. 11 [kg m²] (ours: 1).
    d2 : float
        Rotational linear drag coefficient of Eq. 11 [kg m²/s] (ours: 0).
    """

    mass: float = 100.0
    radius: float = 1.0
    inertia: tuple[float, float, float] | None = None
    volume: float | None = None
    added_mass: tuple[float, ...] | None = None
    d_t: float = 5.0
    d1: float = 1.0
    d2: float = 0.0

    def __post_init__(self) -> None:
        _set(self, "mass", check_physical("vehicle.mass", self.mass, MAX_MASS, "kg"))
        _set(self, "radius", check_physical("vehicle.radius", self.radius, MAX_LENGTH, "m"))
        if self.inertia is not None:
            v = check_vector("vehicle.inertia", self.inertia, 3)
            _set(
                self,
                "inertia",
                tuple(
                    check_physical(f"vehicle.inertia[{i}]", x, MAX_INERTIA, "kg m^2") for i, x in enumerate(v)
                ),
            )
        if self.volume is not None:
            _set(
                self,
                "volume",
                check_physical("vehicle.volume", self.volume, MAX_VOLUME, "m^3", positive=False),
            )
        if self.added_mass is not None:
            _set(
                self,
                "added_mass",
                check_physical_vector(
                    "vehicle.added_mass",
                    self.added_mass,
                    (MAX_MASS,) * 3 + (MAX_INERTIA,) * 3,
                    ("kg",) * 3 + ("kg m^2",) * 3,
                ),
            )
        for name, unit in (("d_t", "kg/m"), ("d1", "kg m^2"), ("d2", "kg m^2/s")):
            _set(
                self,
                name,
                check_physical(f"vehicle.{name}", getattr(self, name), MAX_DRAG, unit, positive=False),
            )


@dataclasses.dataclass(frozen=True)
class DHLink:
    """One revolute joint and the rigid link it drives (standard DH, Table 1).

    The link is modelled as a slender uniform rod from the origin of the
    previous DH frame to the origin of this one (length ``√(a² + d²)``, centre
    of mass at mid-length, inertia ``m L²/12`` about axes across the rod and
    none along it), with displaced volume ``π (dia/2)² L``.

    Parameters
    ----------
    name : str
        Link name; runtime parameters are named after it, e.g. ``m_<name>``.
    joint : str
        Name of the joint coordinate, e.g. ``"q1"``.
    a : float
        DH link length ``a`` [m] (runtime).
    alpha : float
        DH twist ``α`` [rad] (structural).
    d : float
        DH offset ``d`` [m] (runtime).
    theta0 : float
        Joint angle offset [rad], ``θ = q + θ0`` (structural).
    mass : float
        Link mass [kg].
    diameter : float
        Link diameter [m] (buoyancy and strip drag, Eq. 9–10).
    c_d : float
        Cross-flow drag coefficient of the strips (Eq. 9).
    """

    name: str
    joint: str
    a: float
    alpha: float
    d: float = 0.0
    theta0: float = 0.0
    mass: float = 1.0
    diameter: float = 0.1
    c_d: float = 1.0

    def __post_init__(self) -> None:
        for fld in ("name", "joint"):
            v = getattr(self, fld)
            if not isinstance(v, str) or not v.isidentifier():
                raise ConfigError(f"link.{fld}", f"must be an identifier, got {v!r}", "letters, digits, _")
        f = f"link[{self.name}]"
        _set(self, "a", check_physical(f"{f}.a", self.a, MAX_LENGTH, "m", positive=False))
        _set(self, "alpha", check_real(f"{f}.alpha", self.alpha))
        d = check_real(f"{f}.d", self.d)
        if abs(d) > MAX_LENGTH:
            raise ConfigError(f"{f}.d", f"out of range, got {d:g}", f"[-{MAX_LENGTH:g}, {MAX_LENGTH:g}] m")
        _set(self, "d", d)
        _set(self, "theta0", check_real(f"{f}.theta0", self.theta0))
        _set(self, "mass", check_physical(f"{f}.mass", self.mass, MAX_MASS, "kg"))
        _set(self, "diameter", check_physical(f"{f}.diameter", self.diameter, MAX_LENGTH, "m"))
        _set(self, "c_d", check_physical(f"{f}.c_d", self.c_d, MAX_CD, positive=False))
        if math.hypot(self.a, self.d) <= 0.0:
            raise ConfigError(f"{f}.a", "link length sqrt(a^2 + d^2) must be > 0", "a > 0 or d != 0")


@dataclasses.dataclass(frozen=True)
class Mount:
    """Where the manipulator's base frame sits on the vehicle.

    Parameters
    ----------
    direction : tuple of float
        Unit vector in the body frame; the base origin is at
        ``radius · direction`` on the sphere's surface (Table 1, row 3:
        ``(0, 0, 1)``, i.e. ``l_v`` along the body z axis).
    rpy : tuple of float
        Fixed rotation of the base frame relative to the body frame,
        ``Rz(rpy[2]) Ry(rpy[1]) Rx(rpy[0])`` [rad].
    """

    direction: tuple[float, float, float] = (0.0, 0.0, 1.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        d = check_vector("mount.direction", self.direction, 3)
        norm = math.sqrt(sum(x * x for x in d))
        if abs(norm - 1.0) > 1e-9:
            raise ConfigError("mount.direction", f"must be a unit vector, norm {norm:g}", "norm 1")
        _set(self, "direction", d)
        _set(self, "rpy", check_vector("mount.rpy", self.rpy, 3))


@dataclasses.dataclass(frozen=True)
class UVMSDescription:
    """A UVMS to be derived by :func:`uvms.model.build_model`.

    Parameters
    ----------
    vehicle : Vehicle
        The spherical vehicle.
    links : tuple of DHLink
        The manipulator, base to tip.
    mount : Mount
        Placement of the manipulator base on the vehicle.
    active : tuple of str or None
        Generalized coordinates kept, in this order; the others are locked at
        0.  ``None``: all of ``x, y, z, yaw, pitch, roll`` then the joints.
    energy : {"exact", "literal"}
        ``"exact"`` (ours): rigid-body rotational energy from body angular
        velocities; ``"literal"``: Eq. 2 as printed (Euler-angle rates and
        joint rates squared).
    restoring : {"full", "paper"}
        ``"full"`` (ours): ``h = ∂u/∂q``; ``"paper"``: only heave (vehicle's
        net weight, Eq. 16) and the last joint (Eq. 17) are kept.
    rho : float
        Water density [kg/m³].
    g : float
        Gravity [m/s²].
    gauss_points : int
        Gauss–Legendre points per link for the strip-theory drag (Eq. 9–10).
    euler : {"zyx", "zxy"}
        Vehicle orientation: ``"zyx"`` (ours, default), ``R = Rz(yaw) Ry(pitch)
        Rx(roll)``, singular at ``pitch = ±90°``; ``"zxy"``, ``R = Rz(yaw)
        Rx(roll) Ry(pitch)``, singular at ``roll = ±90°`` instead, for motions
        that pitch through ±90° (the references of Eq. 33 go to π).

    Raises
    ------
    ConfigError
        For a value out of its physical range (docs/model.md, "Parameter ranges"),
        and for a description whose ``M(q)`` would be singular at every ``q``: with
        the exact energy, an active joint that turns a rod lying along its own
        axis (``a = 0``) without moving any mass, e.g. such a rod as the last link
        (``links[i]: a rod along its own joint axis has no inertia about it ...``;
        see ``spinning_joints``), or a vehicle without inertia (``rho = 0``
        and Eq. 3) about an active rotation.
    """

    vehicle: Vehicle = dataclasses.field(default_factory=Vehicle)
    links: tuple[DHLink, ...] = ()
    mount: Mount = dataclasses.field(default_factory=Mount)
    active: tuple[str, ...] | None = None
    energy: str = "exact"
    restoring: str = "full"
    rho: float = 1000.0
    g: float = 9.81
    gauss_points: int = 5
    euler: str = "zyx"

    def __post_init__(self) -> None:
        if not isinstance(self.vehicle, Vehicle):
            raise ConfigError("vehicle", "must be a Vehicle")
        if not isinstance(self.mount, Mount):
            raise ConfigError("mount", "must be a Mount")
        if isinstance(self.links, (str, bytes, DHLink)) or not hasattr(self.links, "__iter__"):
            raise ConfigError("links", f"must be a sequence of DHLink, got {self.links!r}")
        links = tuple(self.links)
        for k in links:
            if not isinstance(k, DHLink):
                raise ConfigError("links", f"entries must be DHLink, got {type(k).__name__}")
        _set(self, "links", links)
        names = [k.name for k in links]
        if len(set(names)) != len(names):
            raise ConfigError("links", f"link names must be unique, got {names}")
        joints = [k.joint for k in links]
        all_coords = VEHICLE_COORDINATES + tuple(joints)
        if len(set(all_coords)) != len(all_coords):
            raise ConfigError(
                "links",
                f"joint names must be unique and differ from {', '.join(VEHICLE_COORDINATES)}, got {joints}",
            )
        if self.active is not None:
            if isinstance(self.active, (str, bytes)) or not hasattr(self.active, "__iter__"):
                raise ConfigError(
                    "active",
                    f"must be a list of coordinate names, got {self.active!r}",
                    ", ".join(all_coords),
                )
            act = tuple(self.active)
            if not act:
                raise ConfigError("active", "must name at least one coordinate", ", ".join(all_coords))
            for a in act:
                if a not in all_coords:
                    raise ConfigError("active", f"unknown coordinate {a!r}", ", ".join(all_coords))
            if len(set(act)) != len(act):
                raise ConfigError("active", f"duplicate coordinates in {act}")
            _set(self, "active", act)
        check_choice("energy", self.energy, ENERGY_CHOICES)
        check_choice("restoring", self.restoring, RESTORING_CHOICES)
        check_choice("euler", self.euler, tuple(EULER_AXES))
        _set(self, "rho", check_physical("rho", self.rho, MAX_RHO, "kg/m^3", positive=False))
        _set(self, "g", check_physical("g", self.g, MAX_G, "m/s^2", positive=False))
        GAUSS_POINTS.check("gauss_points", self.gauss_points)
        rotations = [c for c in self.coordinates if c in VEHICLE_COORDINATES[3:]]
        if self.vehicle.inertia is None and self.rho == 0.0 and rotations:
            # Eq. 3 models the sphere with the density of the water: no water, no
            # inertia about the active rotations (a vehicle with zero inertia).
            raise ConfigError(
                "vehicle.inertia",
                f"is zero by Eq. 3 when rho = 0 and {', '.join(rotations)} active; give it",
                f"(0, {MAX_INERTIA:g}] kg m^2 each",
            )
        spin = spinning_joints(self)
        if spin is not None:
            i, spun = spin
            link = self.links[i]
            if len(spun) == 1:
                problem = (
                    f"a rod along its own joint axis has no inertia about it (link "
                    f"{link.name!r}, joint {spun[0]}): M(q) would be singular"
                )
                allowed = f"a > 0, {spun[0]} not in active, or energy='literal'"
            else:
                problem = (
                    f"a rod along its own joint axis has no inertia about it, and joints "
                    f"{', '.join(spun)} together turn it without moving any other mass "
                    f"(link {link.name!r}): M(q) would be singular"
                )
                allowed = f"a > 0, one of {', '.join(spun)} not in active, or energy='literal'"
            raise ConfigError(f"links[{i}]", problem, allowed)

    # -- names ------------------------------------------------------------
    @property
    def all_coordinates(self) -> tuple[str, ...]:
        """Every coordinate of the description (active or locked)."""
        return VEHICLE_COORDINATES + tuple(k.joint for k in self.links)

    @property
    def coordinates(self) -> tuple[str, ...]:
        """The active generalized coordinates, in order."""
        return self.active if self.active is not None else self.all_coordinates

    def runtime_names(self) -> tuple[str, ...]:
        """Names of the runtime parameter vector ``p``, in order.

        Returns
        -------
        tuple of str
        """
        names = ["m_v", "l_v", "V_v", "I_x", "I_y", "I_z"]
        names += [f"A{i}" for i in range(1, 7)]
        names += ["d_t", "d1", "d2", "rho", "g"]
        for k in self.links:
            names += [f"m_{k.name}", f"a_{k.name}", f"d_{k.name}", f"dia_{k.name}", f"cd_{k.name}"]
        return tuple(names)

    def runtime_values(self) -> dict[str, float]:
        """Values of the runtime parameters by name (defaults of Eq. 3 and 5 resolved).

        Returns
        -------
        dict of str to float
        """
        v = self.vehicle
        r = v.radius
        inertia = v.inertia or (8.0 / 15.0 * math.pi * self.rho * r**5,) * 3
        added = v.added_mass or (2.0 / 3.0 * math.pi * self.rho * r**3,) * 3 + (0.0,) * 3
        vol = v.volume if v.volume is not None else 4.0 / 3.0 * math.pi * r**3
        out = {
            "m_v": v.mass,
            "l_v": r,
            "V_v": vol,
            "I_x": inertia[0],
            "I_y": inertia[1],
            "I_z": inertia[2],
            "d_t": v.d_t,
            "d1": v.d1,
            "d2": v.d2,
            "rho": self.rho,
            "g": self.g,
        }
        out.update({f"A{i + 1}": a for i, a in enumerate(added)})
        for k in self.links:
            out.update(
                {
                    f"m_{k.name}": k.mass,
                    f"a_{k.name}": k.a,
                    f"d_{k.name}": k.d,
                    f"dia_{k.name}": k.diameter,
                    f"cd_{k.name}": k.c_d,
                }
            )
        return out

    def structure(self) -> dict[str, Any]:
        """JSON-serialisable description of what the derivation depends on.

        Returns
        -------
        dict
            Active coordinates, DH angles, mount, switches, runtime names.
        """
        return {
            "model": "uvms-description",
            "coordinates": list(self.coordinates),
            "links": [
                [k.name, k.joint, repr(k.alpha), repr(k.theta0), k.a == 0.0, k.d == 0.0] for k in self.links
            ],
            "mount": [list(map(repr, self.mount.direction)), list(map(repr, self.mount.rpy))],
            "energy": self.energy,
            "restoring": self.restoring,
            "gauss_points": self.gauss_points,
            "euler": self.euler,
            "params": list(self.runtime_names()),
        }

    def replace(self, **changes: Any) -> UVMSDescription:
        """Return a copy with fields or runtime parameters changed.

        Parameters
        ----------
        **changes
            Either fields of this class (``rho``, ``vehicle``, ...) or runtime
            parameter names (``m_v``, ``m_<link>``, ``dia_<link>`` ...).
            Changing a DH ``a``/``d`` between zero and non-zero changes the
            structure and is refused (build a new model instead).

        Returns
        -------
        UVMSDescription
        """
        own = {f.name for f in dataclasses.fields(self)}
        direct = {k: v for k, v in changes.items() if k in own}
        veh: dict[str, Any] = {}
        links: dict[str, dict[str, Any]] = {k.name: {} for k in self.links}
        vmap = {"m_v": "mass", "l_v": "radius", "V_v": "volume", "d_t": "d_t", "d1": "d1", "d2": "d2"}
        lmap = {"m": "mass", "a": "a", "d": "d", "dia": "diameter", "cd": "c_d"}
        inertia = list(self.runtime_values()[n] for n in ("I_x", "I_y", "I_z"))
        added = list(self.runtime_values()[f"A{i}"] for i in range(1, 7))
        touched_i = touched_a = False
        for key, value in changes.items():
            if key in own:
                continue
            if key in vmap:
                veh[vmap[key]] = value
            elif key in ("I_x", "I_y", "I_z"):
                inertia["xyz".index(key[-1])] = value
                touched_i = True
            elif key.startswith("A") and key[1:].isdigit() and 1 <= int(key[1:]) <= 6:
                added[int(key[1:]) - 1] = value
                touched_a = True
            else:
                pre, _, lname = key.partition("_")
                if pre in lmap and lname in links:
                    links[lname][lmap[pre]] = value
                else:
                    raise ConfigError(
                        key, "unknown parameter", ", ".join(sorted(own | set(self.runtime_names())))
                    )
        if touched_i:
            veh["inertia"] = tuple(inertia)
        if touched_a:
            veh["added_mass"] = tuple(added)
        new_vehicle = dataclasses.replace(self.vehicle, **veh) if veh else self.vehicle
        new_links = tuple(dataclasses.replace(k, **links[k.name]) if links[k.name] else k for k in self.links)
        new = dataclasses.replace(
            self, vehicle=direct.pop("vehicle", new_vehicle), links=direct.pop("links", new_links), **direct
        )
        return new


def _rot_z(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rot_x(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def spinning_joints(desc: UVMSDescription) -> tuple[int, tuple[str, ...]] | None:
    """Find joint motions that move no mass: the structural singularities of ``M``.

    With positive masses, link lengths and vehicle inertias, ``M(q)`` is singular
    exactly when some ``q̇ ≠ 0`` has zero kinetic energy.  With the literal energy
    (Eq. 2) every joint rate carries ``I_k = m_k L_k²/12 > 0``, so this never
    happens.  With the exact energy the vehicle's own terms (``m_v``, ``I_v``) make
    every vehicle rate cost energy, so the vehicle must be at rest, and a slender
    rod (no inertia along itself) has zero energy only when its points are at
    rest and it turns about its own line.  Link ``k``'s angular velocity relative
    to the vehicle is ``ω_k = Σ_{j ≤ k} q̇_j z_{j−1}``; ``M`` is singular iff
    ``(I − e_k e_kᵀ) ω_k = 0`` for every link ``k`` has a solution with some active
    ``q̇_j ≠ 0`` (``e_k`` the rod's direction).  The first joint of such a
    solution drives a rod lying along its own axis (``a = 0``).  The condition
    involves unit vectors only, so it is tested numerically, well conditioned, at
    three fixed generic configurations of the active joints: singular at all three
    means singular for every ``q`` (a structural singularity, not a singular
    configuration such as ``pitch = ±90°``).

    Parameters
    ----------
    desc : UVMSDescription
        A description whose values are already validated.

    Returns
    -------
    (int, tuple of str) or None
        Index of the first link that spins about its own axis and the active
        joints of the motion, or ``None`` when ``M`` is regular.
    """
    if desc.energy != "exact":
        return None
    coords = desc.coordinates
    active = [i for i, k in enumerate(desc.links) if k.joint in coords]
    if not active:
        return None
    col = {i: c for c, i in enumerate(active)}
    null = None
    for trial in range(3):
        angles = np.random.default_rng(101 + trial).uniform(-math.pi, math.pi, len(desc.links))
        R = np.eye(3)
        Z = np.zeros((3, len(active)))
        rows = []
        for i, link in enumerate(desc.links):
            th = (angles[i] if i in col else 0.0) + link.theta0
            if i in col:
                Z[:, col[i]] = R[:, 2]
            Rth = _rot_z(th)
            seg = R @ (Rth @ np.array([link.a, 0.0, 0.0]) + np.array([0.0, 0.0, link.d]))
            e = seg / np.linalg.norm(seg)
            rows.append((np.eye(3) - np.outer(e, e)) @ Z)
            R = R @ Rth @ _rot_x(link.alpha)
        _, sv, vt = np.linalg.svd(np.vstack(rows))
        if sv[-1] > AXIS_TOL:
            return None
        null = vt[sv <= AXIS_TOL]
    assert null is not None
    used = [j for j in range(len(active)) if np.max(np.abs(null[:, j])) > 1e-3]
    joints = tuple(desc.links[active[j]].joint for j in used)
    return active[used[0]], joints
