"""The paper's 8-DOF UVMS (Section 2: Table 1, Eq. 1–18; READING.md §3 defaults).

A spherical vehicle (6 DOF) carrying a two-link arm mounted on top of the
sphere (Table 1, row 3: ``d = l_v`` along the body z axis).  Link 1 ("d",
length ``d_v``, mass ``m_d``) turns about the body z axis (joint ``q1``); link
2 ("l", length ``l_l``, mass ``m_l``) turns about an axis perpendicular to it
(joint ``q2``), per rows 4–5 of Table 1.  Our reading of the vehicle rows 1–3
is the Z-Y-X Euler angles ``q_z, q_y, q_x`` of Eq. 7 (rows 1–3 taken literally
compose ``Rz Ry Rz``, singular at ``q_y = 0``; see docs/model.md).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, ClassVar

from uvms.errors import ConfigError
from uvms.model.description import (
    GAUSS_POINTS,
    MAX_CD,
    MAX_DRAG,
    MAX_G,
    MAX_INERTIA,
    MAX_LENGTH,
    MAX_MASS,
    MAX_RHO,
    MAX_VOLUME,
    DHLink,
    Mount,
    UVMSDescription,
    Vehicle,
    check_fields,
    physical,
)
from uvms.model.factory import build_model
from uvms.model.model import Model
from uvms.validation import Range

PAPER_8DOF_NAMES = ("x", "y", "z", "yaw", "pitch", "roll", "q1", "q2")


@dataclasses.dataclass(frozen=True)
class Paper8DOFParams:
    """Parameters of the 8-DOF model, with the paper's names (Table 1, 3; READING.md §3).

    Parameters
    ----------
    m_v : float
        Vehicle mass [kg] (Table 3: 100).
    l_v : float
        Vehicle radius [m] (Table 3: 1).
    m_d : float
        Link 1 mass [kg] (ours: 10).
    d_v : float
        Link 1 length, DH ``a`` of row 4 [m] (ours: 0.5).
    m_l : float
        Link 2 mass [kg] (Table 3: 20).
    l_l : float
        Link 2 length, DH ``a`` of row 5 [m] (Table 3: 1).
    dia1, dia2 : float
        Link diameters [m] (ours: 0.1 each), Eq. 9–10.
    c_d : float
        Link cross-flow drag coefficient (ours: 1.0), Eq. 9.
    d_t : float
        Vehicle translational drag coefficient of Eq. 11 [kg/m] (ours: 5).
    d1, d2 : float
        Vehicle rotational drag coefficients of Eq. 11 (ours: 1, 0).
    rho : float
        Water density [kg/m³] (1000).
    g : float
        Gravity [m/s²] (9.81).
    energy : {"exact", "literal"}
        Rigid-body rotational energy (ours) or Eq. 2 as printed.
    restoring : {"full", "paper"}
        ``h = ∂u/∂q`` (ours) or only h3 and h8 (Eq. 15).
    active : tuple of str or None
        Coordinates kept (others locked at 0); ``None``: all eight.
    gauss_points : int
        Gauss–Legendre points per link for the strip drag (ours: 5).
    euler : {"zyx", "zxy"}
        Vehicle orientation convention (see :class:`UVMSDescription`); with the
        exact energy, ``"zyx"`` makes ``M`` singular at ``pitch = ±90°``.
    """

    m_v: float = 100.0
    l_v: float = 1.0
    m_d: float = 10.0
    d_v: float = 0.5
    m_l: float = 20.0
    l_l: float = 1.0
    dia1: float = 0.1
    dia2: float = 0.1
    c_d: float = 1.0
    d_t: float = 5.0
    d1: float = 1.0
    d2: float = 0.0
    rho: float = 1000.0
    g: float = 9.81
    energy: str = "exact"
    restoring: str = "full"
    active: tuple[str, ...] | None = None
    gauss_points: int = 5
    euler: str = "zyx"

    #: Physical range of every numeric field (docs/model.md, "Parameter ranges"); the
    #: validator below and the key table (``uvms keys``) read it.
    RANGES: ClassVar[dict[str, Range]] = {
        "m_v": physical(MAX_MASS, "kg"),
        "l_v": physical(MAX_LENGTH, "m"),
        "m_d": physical(MAX_MASS, "kg"),
        "d_v": physical(MAX_LENGTH, "m"),
        "m_l": physical(MAX_MASS, "kg"),
        "l_l": physical(MAX_LENGTH, "m"),
        "dia1": physical(MAX_LENGTH, "m"),
        "dia2": physical(MAX_LENGTH, "m"),
        "c_d": physical(MAX_CD, positive=False),
        "d_t": physical(MAX_DRAG, "kg/m", positive=False),
        "d1": physical(MAX_DRAG, "kg m^2", positive=False),
        "d2": physical(MAX_DRAG, "kg m^2/s", positive=False),
        "rho": physical(MAX_RHO, "kg/m^3", positive=False),
        "g": physical(MAX_G, "m/s^2", positive=False),
        "gauss_points": GAUSS_POINTS,
    }
    #: Ranges of the runtime parameters that are not fields (``plant.schedule`` keys):
    #: the fields they stand for, and the derived inertias, volume and added masses.
    RUNTIME_RANGES: ClassVar[dict[str, Range]] = {
        "a_d": RANGES["d_v"],
        "a_l": RANGES["l_l"],
        "dia_d": RANGES["dia1"],
        "dia_l": RANGES["dia2"],
        "cd_d": RANGES["c_d"],
        "cd_l": RANGES["c_d"],
        "d_d": Range(low=-MAX_LENGTH, high=MAX_LENGTH, unit="m"),
        "d_l": Range(low=-MAX_LENGTH, high=MAX_LENGTH, unit="m"),
        "V_v": physical(MAX_VOLUME, "m^3", positive=False),
        **{f"I_{a}": physical(MAX_INERTIA, "kg m^2") for a in "xyz"},
        **{f"A{i}": physical(MAX_MASS, "kg", positive=False) for i in (1, 2, 3)},
        **{f"A{i}": physical(MAX_INERTIA, "kg m^2", positive=False) for i in (4, 5, 6)},
    }

    def __post_init__(self) -> None:
        check_fields(self, self.RANGES)
        # validates the rest (switches, active coordinates); both links have a > 0, so
        # no structural singularity (description.spinning_joints) can occur.
        self.description()

    def description(self) -> UVMSDescription:
        """The general description this parameter set stands for.

        Returns
        -------
        UVMSDescription
        """
        links = (
            DHLink(
                "d",
                "q1",
                a=self.d_v,
                alpha=math.pi / 2,
                d=0.0,
                mass=self.m_d,
                diameter=self.dia1,
                c_d=self.c_d,
            ),
            DHLink(
                "l",
                "q2",
                a=self.l_l,
                alpha=-math.pi / 2,
                d=0.0,
                mass=self.m_l,
                diameter=self.dia2,
                c_d=self.c_d,
            ),
        )
        return UVMSDescription(
            vehicle=Vehicle(mass=self.m_v, radius=self.l_v, d_t=self.d_t, d1=self.d1, d2=self.d2),
            links=links,
            mount=Mount(direction=(0.0, 0.0, 1.0)),
            active=self.active,
            energy=self.energy,
            restoring=self.restoring,
            rho=self.rho,
            g=self.g,
            gauss_points=self.gauss_points,
            euler=self.euler,
        )

    def runtime_values(self) -> dict[str, float]:
        """Runtime parameter values by name (``m_l``, ``a_l`` = ``l_l``, ...).

        Returns
        -------
        dict of str to float
        """
        return self.description().runtime_values()

    def structure(self) -> dict[str, Any]:
        """Structure description that keys the cache (see :class:`UVMSDescription`).

        Returns
        -------
        dict
        """
        return self.description().structure()

    def replace(self, **changes: Any) -> Paper8DOFParams:
        """Copy with fields changed; runtime names ``a_d``/``a_l`` are accepted too.

        Parameters
        ----------
        **changes
            Fields of this class, or ``a_d`` (= ``d_v``), ``a_l`` (= ``l_l``),
            ``dia_d``, ``dia_l``.

        Returns
        -------
        Paper8DOFParams
        """
        alias = {"a_d": "d_v", "a_l": "l_l", "dia_d": "dia1", "dia_l": "dia2"}
        fields = {f.name for f in dataclasses.fields(self)}
        out = {}
        for k, v in changes.items():
            k2 = alias.get(k, k)
            if k2 not in fields:
                raise ConfigError(k, "unknown parameter of paper-8dof", ", ".join(sorted(fields)))
            out[k2] = v
        return dataclasses.replace(self, **out)


def paper_8dof(*, params: Paper8DOFParams | None = None, **overrides: Any) -> Model:
    """The paper's 8-DOF UVMS (Section 2) with READING.md §3 defaults.

    Parameters
    ----------
    params : Paper8DOFParams, optional
        Complete parameter set; keyword overrides are applied on top of it.
    **overrides
        Fields of :class:`Paper8DOFParams`, e.g. ``m_l=25.0`` or
        ``energy="literal"``.

    Returns
    -------
    Model
        ``names = ("x", "y", "z", "yaw", "pitch", "roll", "q1", "q2")`` (the
        paper's ``x_v, y_v, z_v, q_z, q_y, q_x, q1, q2``) unless ``active``
        selects fewer.
    """
    base = params if params is not None else Paper8DOFParams()
    prm = base.replace(**overrides)
    return build_model(prm.description(), params=prm)
