"""The paper's 4-DOF case study (Section 5, Table 3; READING.md §2).

Plane x–z with z up and gravity ``−g ẑ``; ``q = [x, z, θ, φ]`` (Eq. 34): surge,
heave, pitch ``θ`` (counter-clockwise, from +x towards +z) and the joint ``φ``
relative to the vehicle.  The link is pivoted on the sphere's surface at body
point ``(l_v, 0)`` and its absolute angle is ``θ + φ``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any, ClassVar

from uvms.errors import ConfigError
from uvms.model.description import (
    ENERGY_CHOICES,
    MAX_DRAG,
    MAX_G,
    MAX_INERTIA,
    MAX_LENGTH,
    MAX_MASS,
    MAX_RHO,
    RESTORING_CHOICES,
    check_fields,
    physical,
)
from uvms.model.model import Model, get_structure
from uvms.validation import Range, check_choice

if TYPE_CHECKING:
    from uvms.model.symbolic import SymbolicModel

#: Modules whose code the 4-DOF derivation runs (beyond
#: :data:`uvms.model.model.DERIVATION_DEPS`): their digests key the cache.
PAPER4_DEPS = ("uvms.model.paper4",)


@dataclasses.dataclass(frozen=True)
class Paper4DOFParams:
    """Physical parameters of the 4-DOF case study (Table 3, READING.md §2).

    Parameters
    ----------
    m_v : float
        Vehicle mass [kg] (Table 3: 100).
    m_l : float
        Link mass [kg] (Table 3: 20); may be varied at run time (Eq. 36).
    l_v : float
        Vehicle (sphere) radius [m] (Table 3: 1).
    l_l : float
        Link length [m] (Table 3: 1).
    dia : float
        Link diameter [m] (READING.md §2: 0.1), sets the link volume
        ``V_l = π (dia/2)² l_l``.
    E : tuple of float
        Added mass / inertia on ``(x, z, θ, φ)`` [kg, kg, kg m², kg m²]
        (Table 3: 2, 2, 1, 1).
    F : tuple of float
        Quadratic drag coefficients, ``D_i = F_i |q̇_i| q̇_i``
        [kg/m, kg/m, kg m², kg m²] (Table 3: 5, 5, 1, 1).
    rho : float
        Water density [kg/m³] (1000).
    g : float
        Gravity [m/s²] (9.81).
    I_v : float or None
        Vehicle pitch inertia [kg m²]; ``None`` means Eq. 3,
        ``(8/15) π ρ l_v⁵``.
    energy : {"exact", "literal"}
        Rotational energy of the link (structural): exact, with its absolute
        rate ``θ̇ + φ̇`` (ours), or Eq. 2 as printed, ``½ I2 φ̇²``.
    restoring : {"full", "paper"}
        ``h = ∂u/∂q`` (ours) or only h3 and h8 as in Eq. 15 (structural).
    """

    m_v: float = 100.0
    m_l: float = 20.0
    l_v: float = 1.0
    l_l: float = 1.0
    dia: float = 0.1
    E: tuple[float, ...] = (2.0, 2.0, 1.0, 1.0)
    F: tuple[float, ...] = (5.0, 5.0, 1.0, 1.0)
    rho: float = 1000.0
    g: float = 9.81
    I_v: float | None = None
    energy: str = "exact"
    restoring: str = "full"

    #: Physical range of every numeric field (docs/model.md, "Parameter ranges"); the
    #: validator below and the key table (``uvms keys``) read it.
    RANGES: ClassVar[dict[str, Range | tuple[Range, ...]]] = {
        "m_v": physical(MAX_MASS, "kg"),
        "m_l": physical(MAX_MASS, "kg"),
        "l_v": physical(MAX_LENGTH, "m"),
        "l_l": physical(MAX_LENGTH, "m"),
        "dia": physical(MAX_LENGTH, "m"),
        "E": (physical(MAX_MASS, "kg", positive=False),) * 2
        + (physical(MAX_INERTIA, "kg m^2", positive=False),) * 2,
        "F": (physical(MAX_DRAG, "kg/m", positive=False),) * 2
        + (physical(MAX_DRAG, "kg m^2", positive=False),) * 2,
        "rho": physical(MAX_RHO, "kg/m^3", positive=False),
        "g": physical(MAX_G, "m/s^2", positive=False),
        "I_v": physical(MAX_INERTIA, "kg m^2"),
    }

    def __post_init__(self) -> None:
        check_choice("energy", self.energy, ENERGY_CHOICES)
        check_choice("restoring", self.restoring, RESTORING_CHOICES)
        # With m_v, m_l, l_l > 0 and I_v + E[2] > 0, M(q) is positive definite for every q
        # (no structural singularity): the joint always carries m_l l_l²/4 + I_l (or E[3]).
        check_fields(self, self.RANGES)
        if self.I_v is None and self.rho == 0.0 and self.E[2] == 0.0:
            raise ConfigError(
                "I_v", "is zero by Eq. 3 when rho = 0; give I_v or E[2] > 0", f"(0, {MAX_INERTIA:g}] kg m^2"
            )

    @property
    def vehicle_inertia(self) -> float:
        """Pitch inertia of the vehicle [kg m²] (``I_v`` or Eq. 3)."""
        if self.I_v is not None:
            return self.I_v
        return 8.0 / 15.0 * math.pi * self.rho * self.l_v**5

    def structure(self) -> dict[str, Any]:
        """Structure description that keys the cache (the switches; no values).

        Returns
        -------
        dict
        """
        return {
            "model": "paper-4dof",
            "energy": self.energy,
            "restoring": self.restoring,
            "params": list(PARAM_ORDER),
        }

    def runtime_values(self) -> dict[str, float]:
        """Entries of the runtime parameter vector ``p`` by name.

        Returns
        -------
        dict of str to float
        """
        out = {
            "m_v": self.m_v,
            "m_l": self.m_l,
            "l_v": self.l_v,
            "l_l": self.l_l,
            "dia": self.dia,
            "I_v": self.vehicle_inertia,
            "rho": self.rho,
            "g": self.g,
        }
        out.update({f"E{i + 1}": v for i, v in enumerate(self.E)})
        out.update({f"F{i + 1}": v for i, v in enumerate(self.F)})
        return out


PARAM_ORDER = (
    "m_v",
    "m_l",
    "l_v",
    "l_l",
    "dia",
    "I_v",
    "E1",
    "E2",
    "E3",
    "E4",
    "F1",
    "F2",
    "F3",
    "F4",
    "rho",
    "g",
)


def derive_paper_4dof(energy: str = "exact", restoring: str = "full") -> SymbolicModel:
    """Derive the 4-DOF model symbolically (READING.md §2).

    Parameters
    ----------
    energy : {"exact", "literal"}
        ``"exact"``: the link's rotational energy uses its absolute rate
        ``θ̇ + φ̇``; ``"literal"``: Eq. 2 as printed, ``½ I2 φ̇²``.
    restoring : {"full", "paper"}
        ``"full"``: ``h = ∂u/∂q``; ``"paper"``: only ``h3`` (vehicle's net
        weight on heave) and ``h8`` (link on the joint), Eq. 15–17.

    Returns
    -------
    SymbolicModel
    """
    import sympy as sp  # only when deriving

    from uvms.model.symbolic import lagrange

    P = {name: sp.Symbol(name, real=True) for name in PARAM_ORDER}
    x, z, th, ph = q = sp.symbols("x z pitch joint", real=True)
    qd = sp.symbols("xd zd pitchd jointd", real=True)
    xd, zd, thd, phd = qd
    m_v, m_l, l_v, l_l, dia, I_v = (P[k] for k in ("m_v", "m_l", "l_v", "l_l", "dia", "I_v"))
    rho, g = P["rho"], P["g"]
    E = [P[f"E{i}"] for i in range(1, 5)]
    F = [P[f"F{i}"] for i in range(1, 5)]

    # Link centre of mass in the world (pivot at body point (l_v, 0)).
    cx = x + l_v * sp.cos(th) + l_l / 2 * sp.cos(th + ph)
    cz = z + l_v * sp.sin(th) + l_l / 2 * sp.sin(th + ph)
    cxd = sum(sp.diff(cx, a) * b for a, b in zip(q, qd, strict=True))
    czd = sum(sp.diff(cz, a) * b for a, b in zip(q, qd, strict=True))
    I_l = m_l * l_l**2 / 12  # uniform rod, READING.md §2
    half = sp.Rational(1, 2)
    link_rate = thd + phd if energy == "exact" else phd
    T = (
        half * (m_v + E[0]) * xd**2
        + half * (m_v + E[1]) * zd**2
        + half * (I_v + E[2]) * thd**2
        + half * E[3] * phd**2
        + half * m_l * (cxd**2 + czd**2)
        + half * I_l * link_rate**2
    )
    V_v = sp.Rational(4, 3) * sp.pi * l_v**3
    V_l = sp.pi * (dia / 2) ** 2 * l_l
    u = (m_v - rho * V_v) * g * z + (m_l - rho * V_l) * g * cz
    h = None
    if restoring == "paper":
        h = sp.Matrix([0, (m_v - rho * V_v) * g, 0, sp.diff(u, ph)])
    D = sp.Matrix([F[i] * sp.Abs(v) * v for i, v in enumerate(qd)])
    return lagrange(
        T,
        u,
        D,
        q,
        qd,
        tuple(P[k] for k in PARAM_ORDER),
        h=h,
        extra={"energy": energy, "restoring": restoring},
    )


def paper_4dof(
    *,
    energy: str | None = None,
    restoring: str | None = None,
    params: Paper4DOFParams | None = None,
    **overrides: Any,
) -> Model:
    """The paper's 4-DOF case study with Table 3 values (READING.md §2).

    Parameters
    ----------
    energy : {"exact", "literal"}, optional
        Rotational energy of the link: exact (default, ours) or Eq. 2 as
        printed (the paper's); default that of ``params``.
    restoring : {"full", "paper"}, optional
        ``h = ∂u/∂q`` in full (default, ours) or truncated to h3 and h8 as in
        Eq. 15 (the paper's); default that of ``params``.
    params : Paper4DOFParams, optional
        Complete parameter set; keyword overrides are applied on top of it.
    **overrides
        Fields of :class:`Paper4DOFParams`, e.g. ``m_l=25.0``.

    Returns
    -------
    Model
        ``n = 4``, ``names = ("x", "z", "pitch", "joint")``.
    """
    base = params if params is not None else Paper4DOFParams()
    fields = {f.name for f in dataclasses.fields(Paper4DOFParams)}
    for k in overrides:
        if k not in fields:
            raise ConfigError(k, "unknown parameter of paper-4dof", ", ".join(sorted(fields)))
    changes = dict(overrides)
    if energy is not None:
        changes["energy"] = energy
    if restoring is not None:
        changes["restoring"] = restoring
    prm = dataclasses.replace(base, **changes) if changes else base
    return _model(prm)


def _model(prm: Paper4DOFParams) -> Model:
    """The model of a parameter set (also ``Model.with_params`` on a structural change)."""
    st = get_structure(
        prm.structure(),
        lambda: derive_paper_4dof(prm.energy, prm.restoring),
        angular=(False, False, True, True),
        deps=PAPER4_DEPS,
    )
    return Model(st, prm, rebuild=_model)
