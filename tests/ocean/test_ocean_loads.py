"""The flow's loads on a model (uvms.ocean._loads) against closed forms and finite differences.

- a link held still in a uniform current feels the strip-theory drag of its projected
  length, ½ ρ C_D d (L |sin α|) |u⊥| ..., and its moment about the pivot;
- every load's generalized force is ``Jᵀ f`` of the point (virtual work against finite
  differences of the point positions), on the 4-DOF, the 8-DOF and a vehicle file;
- in still water the flow adds nothing, whatever the motion;
- an uncontrolled, neutrally buoyant vehicle drifts up to the current's speed along the
  closed form of its drag law (quadratic: a hyperbola; linear: an exponential).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvms.model import model_by_name
from uvms.model.chain import Body, ChainSystem, chain_model
from uvms.model.kinematics import chain_of
from uvms.ocean import _loads
from uvms.ocean.current import CurrentSpec
from uvms.ocean.environment import Ocean, flow_geometry

RHO = 1000.0


def _flow(model, cd=1.2, ca=1.0):
    g, mor = flow_geometry(chain_of(model), cd, ca)
    ws = _loads.workspace(g, mor.shape[0])
    return g, mor, ws


def _pts(ws, g):
    return _loads.points(ws, g)


def _stage(model, g, mor, q, qd, U, UD):
    """The generalized force by the simulator's path: the geometry block, then stage_loads."""
    n = model.n
    P = mor.shape[0]
    A = np.zeros(_loads.block_size(n, P))
    JB = np.zeros((_loads.sizes(g)[0], 6, n))
    _loads.geometry(np.asarray(q, float), g, _loads.workspace(g, P), JB, np.zeros(n), A)
    veh, gen = _loads.vehicle_table(g)
    out = np.zeros(n)
    _loads.stage_loads(
        np.asarray(qd, float), A, np.zeros_like(A), 0.0, mor, veh, gen, U, UD, np.zeros(A.size + 24), out
    )
    return out


def _loads_at(model, q, qd, u, ud, cd=1.2, ca=1.0):
    g, mor, ws = _flow(model, cd, ca)
    P = mor.shape[0]
    U = np.broadcast_to(np.asarray(u, float), (P, 3)).copy()
    UD = np.broadcast_to(np.asarray(ud, float), (P, 3)).copy()
    return _stage(model, g, mor, q, qd, U, UD), ws, mor


@pytest.mark.parametrize("phi", [0.0, 0.4, -1.1, math.pi / 2])
def test_link_held_still_feels_the_drag_of_its_projected_length(phi):
    model = model_by_name("paper-4dof")
    p = model.params
    cd, speed = 1.2, 0.5
    # the vehicle's own law (F on x, z) also feels the current: subtract it to isolate the link
    q = np.array([0.3, -0.2, 0.0, phi])
    out, ws, _ = _loads_at(model, q, np.zeros(4), (speed, 0.0, 0.0), (0.0, 0.0, 0.0), cd=cd)
    veh = np.zeros(4)
    veh[0] = p.F[0] * speed * speed  # F |0 - u| (0 - u) subtracted from 0: +F u²
    link = out - veh
    # the link lies along (cos a, 0, sin a) with a = θ + φ = φ (pitch turns x to +z)
    e = np.array([math.cos(phi), 0.0, math.sin(phi)])
    u = np.array([speed, 0.0, 0.0])
    un = u - (u @ e) * e
    k = 0.5 * RHO * cd * p.dia
    force = k * p.l_l * np.linalg.norm(un) * un  # = ½ρC_D d (L|sin a|) u sin a ...
    assert np.linalg.norm(un) == pytest.approx(speed * abs(math.sin(phi)), abs=1e-15)
    np.testing.assert_allclose(link[[0, 1]], force[[0, 2]], rtol=1e-12, atol=1e-12)
    # the moment about the pivot: ∫ s ds = L²/2 along the link, about -y (the joint's axis)
    moment = k * np.linalg.norm(un) * p.l_l**2 / 2.0 * np.cross(e, un)
    np.testing.assert_allclose(link[3], -moment[1], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(link[2], link[3] + (np.cross([p.l_v, 0, 0], force))[1] * -1.0, atol=1e-12)


def _positions(model, q):
    g, mor, ws = _flow(model)
    _loads.flow_state(np.asarray(q, float), np.zeros(model.n), g, ws)
    x, _, e = _pts(ws, g)
    return x.copy(), e.copy()


@pytest.mark.parametrize("name", ["paper-4dof", "paper-8dof", "bluerov2-heavy-alpha5"])
def test_generalized_force_is_the_transpose_of_the_point_jacobians(name):
    """Virtual work: Q·δq = Σ f_p · δx_p for every load, against central differences."""
    model = model_by_name(name)
    rng = np.random.default_rng(3)
    n = model.n
    q = rng.uniform(-0.5, 0.5, n)
    qd = rng.uniform(-0.5, 0.5, n)
    g, mor, ws = _flow(model)
    P = mor.shape[0]
    U = rng.normal(size=(P, 3))
    UD = rng.normal(size=(P, 3))
    _loads.flow_state(q, qd, g, ws)
    x0 = _pts(ws, g)[0].copy()
    # the point velocities are the Jacobians times q̇
    h = 1e-6
    xp, _ = _positions(model, q + h * qd)
    xm, _ = _positions(model, q - h * qd)
    _loads.flow_state(q, qd, g, ws)
    np.testing.assert_allclose(_pts(ws, g)[1], (xp - xm) / (2 * h), atol=1e-7)
    assert np.allclose(_pts(ws, g)[0], x0)
    out = _stage(model, g, mor, q, qd, U, UD)
    # the strip forces, recomputed here from the points' state
    x, xv, e = (a.copy() for a in _pts(ws, g))
    forces = np.zeros((P, 3))
    for j in range(1, P):
        vr, v = xv[j] - U[j], xv[j]
        vrn, vn = vr - (vr @ e[j]) * e[j], v - (v @ e[j]) * e[j]
        an = UD[j] - (UD[j] @ e[j]) * e[j]
        forces[j] = -mor[j, 0] * (np.linalg.norm(vrn) * vrn - np.linalg.norm(vn) * vn) + mor[j, 1] * an
    # the vehicle's part: take it out by switching the strips off
    mor0 = mor.copy()
    mor0[1:] = 0.0
    veh = _stage(model, g, mor0, q, qd, U, UD)
    for i in range(n):
        dq = np.zeros(n)
        dq[i] = h
        xp, _ = _positions(model, q + dq)
        xm, _ = _positions(model, q - dq)
        work = float(np.sum(forces[1:] * (xp[1:] - xm[1:]) / (2 * h)))
        assert out[i] - veh[i] == pytest.approx(work, rel=1e-6, abs=1e-6), (name, i)


@pytest.mark.parametrize("name", ["paper-4dof", "paper-8dof", "bluerov2-heavy-alpha5"])
def test_still_water_adds_nothing(name):
    model = model_by_name(name)
    rng = np.random.default_rng(5)
    q, qd = rng.uniform(-1, 1, model.n), rng.uniform(-1, 1, model.n)
    out, _, _ = _loads_at(model, q, qd, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    # zero up to the round-off of the fused |v_r| v_r − |v| v (the same velocity twice)
    np.testing.assert_allclose(out, 0.0, atol=1e-12)


def _drifter(linear: float, quadratic: float, mass: float = 50.0, added: float = 10.0):
    body = Body(
        name="vehicle",
        mass=mass,
        inertia=((1.0, 0, 0), (0, 1.0, 0), (0, 0, 1.0)),
        added_mass=tuple(
            tuple(added if (i == j == 0) else (1.0 if i == j else 0.0) for j in range(6)) for i in range(6)
        ),
        linear_damping=tuple(tuple(linear if (i == j == 0) else 0.0 for j in range(6)) for i in range(6)),
        quadratic_damping=tuple(
            tuple(quadratic if (i == j == 0) else 0.0 for j in range(6)) for i in range(6)
        ),
        volume=mass / RHO,  # neutrally buoyant
    )
    system = ChainSystem(
        name="drifter", bodies=(body,), vehicle=(("x", "prismatic", (1.0, 0.0, 0.0)),), rho=RHO
    )
    return chain_model(system)


@pytest.mark.parametrize(("linear", "quadratic"), [(0.0, 40.0), (25.0, 0.0)])
def test_a_neutral_vehicle_drifts_up_to_the_current_along_its_drag_law(linear, quadratic):
    from uvms.control import build_controller
    from uvms.sim import ClosedLoop, SimOptions, simulate

    model = _drifter(linear, quadratic)
    speed = 0.5
    ocean = Ocean(current=CurrentSpec.from_config({"type": "constant", "speed": speed}))
    ctrl = build_controller({"type": "pid", "L": 0.01, "K_P": 0.0, "K_D": 0.0, "K_I": 0.0}, 1)
    loop = ClosedLoop(plant=model, controller=ctrl, reference=np.zeros((1, 6)), environment=ocean)
    res = simulate(loop, 20.0, options=SimOptions(substeps=4))
    assert not res.diverged, res.message
    m = 50.0 + 10.0
    t = res.t
    if quadratic:
        exact = speed - speed / (1.0 + quadratic * speed * t / m)
    else:
        exact = speed * (1.0 - np.exp(-linear * t / m))
    # the drag is linearised in q̇ over each period (docs/environment.md): second order in the
    # rate change over a period, 1e-6 of the speed here (per-stage evaluation gave 1e-8)
    np.testing.assert_allclose(res.qd[:, 0], exact, atol=1e-6)
    assert res.qd[-1, 0] > 0.8 * speed  # it does drift (0.87 of the speed after 20 s)
    # the recorded water velocity at the vehicle is the current
    np.testing.assert_allclose(res.signals["environment.current_x"], speed)
