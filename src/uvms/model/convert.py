"""The paper's models as :class:`~uvms.model.chain.ChainSystem`: the numeric kernel's oracles.

The symbolic models (Lagrange, SymPy) and the numeric kernel (Newton–Euler) are two
independent computations of the same equations; on the paper's models they agree to
round-off (tests/model/test_chain_kernel.py), which checks both.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from uvms.errors import ConfigError
from uvms.model._frames import rx as _rx
from uvms.model._frames import ry as _ry
from uvms.model._frames import rz as _rz
from uvms.model.chain import EULER_CHAINS, VEHICLE_AXES, Body, ChainSystem, Strip, _mat, _vec
from uvms.model.description import UVMSDescription


def rod_inertia(mass: float, axis: np.ndarray) -> np.ndarray:
    """Inertia of a thin uniform rod about its centre: ``m L²/12 (I − e eᵀ)``.

    Parameters
    ----------
    mass : float
        [kg].
    axis : ndarray (3,)
        The rod, end minus start [m].

    Returns
    -------
    ndarray (3, 3)
    """
    length = float(np.linalg.norm(axis))
    e = axis / length
    return mass * length**2 / 12.0 * (np.eye(3) - np.outer(e, e))


def _need_exact(energy: str, restoring: str) -> None:
    if energy != "exact" or restoring != "full":
        raise ConfigError(
            "energy",
            f"the numeric kernel computes the exact equations, not {energy!r}, {restoring!r}",
            "energy = 'exact', restoring = 'full'",
        )


def from_description(desc: UVMSDescription) -> ChainSystem:
    """The chain of a symbolic :class:`~uvms.model.UVMSDescription` (the 8-DOF model's).

    Parameters
    ----------
    desc : UVMSDescription
        With ``energy = "exact"`` and ``restoring = "full"``.

    Returns
    -------
    ChainSystem
    """
    _need_exact(desc.energy, desc.restoring)
    val = desc.runtime_values()
    active = desc.coordinates
    vehicle = tuple((c, *VEHICLE_AXES[c]) for c in EULER_CHAINS[desc.euler] if c in active)
    A = [val[f"A{i}"] for i in range(1, 7)]
    bodies = [
        Body(
            name="vehicle",
            mass=val["m_v"],
            inertia=_mat(np.diag([val["I_x"], val["I_y"], val["I_z"]])),
            added_mass=_mat(np.diag(A)),
            volume=val["V_v"],
        )
    ]
    r, p_, y_ = desc.mount.rpy
    Ro = _rz(y_) @ _ry(p_) @ _rx(r)
    to = np.asarray(desc.mount.direction) * val["l_v"]
    for link in desc.links:
        seg = np.array([link.a, 0.0, link.d])  # the rod, in the frame after Rz(θ)
        moving = link.joint in active
        bodies.append(
            Body(
                name=f"link_{link.name}",
                parent=len(bodies) - 1,
                joint="revolute" if moving else "fixed",
                coordinate=link.joint if moving else None,
                origin_rotation=_mat(Ro if moving else Ro @ _rz(link.theta0)),
                origin_position=_vec(to),
                offset=link.theta0,
                mass=link.mass,
                center_of_mass=_vec(seg / 2.0),
                inertia=_mat(rod_inertia(link.mass, seg)),
                volume=math.pi * (link.diameter / 2.0) ** 2 * float(np.linalg.norm(seg)),
                center_of_buoyancy=_vec(seg / 2.0),
                strips=(Strip(ZERO, _vec(seg), link.diameter, link.c_d, desc.gauss_points),),
            )
        )
        Ro, to = _rx(link.alpha), seg
    general = []
    for c in active:
        if c in ("x", "y", "z"):
            general.append((c, 0.0, 0.0, val["d_t"]))
        elif c in ("yaw", "pitch", "roll"):
            general.append((c, 0.0, val["d2"], val["d1"]))
    last = len(bodies) - 1
    return ChainSystem(
        name="paper-8dof",
        bodies=tuple(bodies),
        vehicle=vehicle,
        rho=val["rho"],
        g=val["g"],
        general=tuple(general),
        end_effector=(last, _vec(to)),
        summary="the paper's 8-DOF UVMS, on the numeric kernel",
        size=(2.0 * val["l_v"],) * 3,
    )


ZERO = (0.0, 0.0, 0.0)


def from_paper4(params: Any) -> ChainSystem:
    """The chain of the paper's 4-DOF model (``uvms.model.Paper4DOFParams``).

    The 4-DOF model's added mass ``E`` and drag ``F`` act on the generalized rates
    themselves (READING.md §2), so they are the chain's per-coordinate terms; its pitch
    turns the body's x axis towards world z (``z = l_v sin θ`` at the pivot), which is a
    rotation about −y.

    Parameters
    ----------
    params : Paper4DOFParams
        With ``energy = "exact"`` and ``restoring = "full"``.

    Returns
    -------
    ChainSystem
    """
    _need_exact(params.energy, params.restoring)
    val = params.runtime_values()
    I_v = val["I_v"]
    l_v, l_l, dia = val["l_v"], val["l_l"], val["dia"]
    seg = np.array([l_l, 0.0, 0.0])
    minus_y = (0.0, -1.0, 0.0)
    vehicle = (
        ("x", "prismatic", (1.0, 0.0, 0.0)),
        ("z", "prismatic", (0.0, 0.0, 1.0)),
        ("pitch", "revolute", minus_y),
    )
    bodies = (
        Body(
            name="vehicle",
            mass=val["m_v"],
            inertia=_mat(np.diag([I_v, I_v, I_v])),
            volume=4.0 / 3.0 * math.pi * l_v**3,
        ),
        Body(
            name="link",
            parent=0,
            joint="revolute",
            coordinate="joint",
            axis=minus_y,
            origin_position=(l_v, 0.0, 0.0),
            mass=val["m_l"],
            center_of_mass=_vec(seg / 2.0),
            inertia=_mat(rod_inertia(val["m_l"], seg)),
            volume=math.pi * (dia / 2.0) ** 2 * l_l,
            center_of_buoyancy=_vec(seg / 2.0),
            # The link's drag is the paper's law on the joint rate (`general` below), so its
            # cylinder has no drag coefficient here: it gives the ocean's Morison loads
            # their geometry (uvms.ocean), and nothing in still water.
            strips=(Strip(ZERO, _vec(seg), dia, 0.0, 5),),
        ),
    )
    names = ("x", "z", "pitch", "joint")
    general = tuple((c, val[f"E{i + 1}"], 0.0, val[f"F{i + 1}"]) for i, c in enumerate(names))
    return ChainSystem(
        name="paper-4dof",
        bodies=bodies,
        vehicle=vehicle,
        rho=val["rho"],
        g=val["g"],
        general=general,
        end_effector=(1, _vec(seg)),
        summary="the paper's 4-DOF case study, on the numeric kernel",
        size=(2.0 * l_v,) * 3,
    )
