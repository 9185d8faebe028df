"""Controllers as discrete updates, and the tuner as a wrapper that composes."""

from __future__ import annotations

import numpy as np
import pytest

from uvms.control import (
    PID,
    REGISTRY,
    SMC,
    TDC,
    TDCTSMPID,
    ComputedTorque,
    FuzzyGainTuner,
    build_controller,
    build_tuner,
    tde_time_constant,
)
from uvms.errors import ConfigError
from uvms.fuzzy import paper_fis


def _call(ctrl, n, q, qd, qr, qdr, qddr, Mn=None, nn=None, gain=None, cs=None, k=0):
    cp = ctrl.pack(n)
    cs = np.zeros(ctrl.state_size(n)) if cs is None else cs
    tau = np.zeros(n)
    ctrl.functions()["controller_step"](
        cp,
        cs,
        k,
        k * ctrl.L,
        ctrl.L,
        np.asarray(q, float),
        np.asarray(qd, float),
        np.asarray(qr, float),
        np.asarray(qdr, float),
        np.asarray(qddr, float),
        np.zeros((n, n)) if Mn is None else Mn,
        np.zeros(n) if nn is None else nn,
        np.ones(n) if gain is None else gain,
        tau,
    )
    return tau, cs


def test_registry_names():
    assert {"tdc", "tdc-tsm-pid", "smc", "pid", "ctc"} <= set(REGISTRY)


def test_proposed_law_with_zero_gains_is_conventional_tdc():
    """Eq. 31 with N1 = N2 = 0 reduces to Eq. 28, sample by sample."""
    n = 2
    a = TDC.from_config({"L": 0.01, "M_bar": [1.0, 2.0]}, n)
    b = TDCTSMPID.from_config({"L": 0.01, "M_bar": [1.0, 2.0], "N1": 0.0, "N2": 0.0}, n)
    csa = csb = None
    rng = np.random.default_rng(0)
    for k in range(5):
        q, qd, qr = rng.normal(size=(3, n))
        ta, csa = _call(a, n, q, qd, qr, qr, qr, cs=csa, k=k)
        tb, csb = _call(b, n, q, qd, qr, qr, qr, cs=csb, k=k)
        np.testing.assert_array_equal(ta, tb)


def test_proposed_sliding_terms_eq31():
    """First sample: τ = M̄ u + N1 g sat(s/φ) + N2 g s, s = ė + λe + λ²/2 L e (no history)."""
    c = TDCTSMPID.from_config(
        {
            "L": 0.01,
            "M_bar": [2.0],
            "k_D": 3.0,
            "k_P": 4.0,
            "lambda1": 5.0,
            "phi": 0.1,
            "N1": 7.0,
            "N2": 11.0,
        },
        1,
    )
    e, ed, qddr = 0.2, -0.1, 0.5
    g = np.array([0.3])
    tau, _ = _call(c, 1, [0.0], [0.0], [e], [ed], [qddr], gain=g)
    s = ed + 5 * e + 12.5 * (e * 0.01)
    expected = 2.0 * (qddr + 3 * ed + 4 * e) + 7 * 0.3 * max(-1, min(1, s / 0.1)) + 11 * 0.3 * s
    assert tau[0] == pytest.approx(expected, rel=1e-14)


def test_smc_and_ctc_use_the_nominal_model():
    Mn = np.array([[2.0, 0.5], [0.5, 1.0]])
    nn = np.array([3.0, -1.0])
    q, qd, qr, qdr, qddr = [0.1, 0.2], [0.0, 0.1], [0.3, 0.1], [0.2, 0.0], [1.0, -1.0]
    smc = SMC.from_config({"lambda": 2.0, "K": 5.0, "phi": 0.5}, 2)
    tau, _ = _call(smc, 2, q, qd, qr, qdr, qddr, Mn=Mn, nn=nn)
    e, ed = np.subtract(qr, q), np.subtract(qdr, qd)
    s = ed + 2 * e
    np.testing.assert_allclose(
        tau, Mn @ (np.array(qddr) + 2 * ed) + nn + 5 * np.clip(s / 0.5, -1, 1), rtol=1e-14
    )
    ctc = ComputedTorque.from_config({"k_D": 3.0, "k_P": 4.0}, 2)
    tau, _ = _call(ctc, 2, q, qd, qr, qdr, qddr, Mn=Mn, nn=nn)
    np.testing.assert_allclose(tau, Mn @ (np.array(qddr) + 3 * ed + 4 * e) + nn, rtol=1e-14)
    assert smc.needs_model and smc.nominal == "rigid" and ctc.nominal == "full"


def test_fuzzy_tuner_tunes_any_tunable_controller():
    for kind in ("pid", "smc", "tdc-tsm-pid"):
        cfg = {"type": kind, "L": 0.002, "tuner": {"type": "fuzzy"}}
        ctrl = build_controller(cfg, 4)
        tuner = build_tuner(cfg, ctrl, 4)
        assert ctrl.type_name == kind and isinstance(tuner, FuzzyGainTuner)
        assert tuner.kind == "tuner" and set(tuner.functions()) == {"tuner_features", "tuner_kernel"}
        # λ of the tuner's surface defaults to the controller's own λ where it has one
        lam = ctrl.surface_lambda or (5.0,) * 4
        assert tuner.lam == lam
    for kind in ("tdc", "ctc"):
        cfg = {"type": kind, "tuner": {"type": "fuzzy"}}
        with pytest.raises(ConfigError, match=r"^controller.tuner: controller '\w+' has no gains"):
            build_tuner(cfg, build_controller(cfg, 4), 4)
    assert build_tuner({"type": "pid", "tuner": {"type": "none"}}, PID(L=0.001), 4) is None


def test_tuner_gain_scales_pid_and_follows_the_fis():
    """PID wrapped by the fuzzy tuner: τ = k_fuzz(s, ṡ) × PID; k_fuzz equals the FIS output."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parents[1] / "sim"))
    from plants import LinearPlant

    from uvms.sim import ClosedLoop, simulate

    pl = LinearPlant(n=1, m=1.0, c=1.0, k=1.0)
    ref = np.array([[1.0, 0, 0, 0, 0, 0]])
    base = PID(L=0.01, K_P=(30.0,), K_I=(1.0,), K_D=(5.0,))
    tuner = FuzzyGainTuner.from_config(
        {"s_scale": 2.0, "sdot_scale": 20.0, "surface": "exact"}, 1, controller=base
    )
    r0 = simulate(ClosedLoop(pl, base, reference=ref), 1.0)
    r1 = simulate(ClosedLoop(pl, base, reference=ref, tuner=tuner), 1.0)
    assert np.all(np.isnan(r0.k_fuzz)) and np.all(np.isfinite(r1.k_fuzz))
    # Recompute the tuner's inputs from the record and compare k_fuzz with the FIS itself.
    L, lam = 0.01, 5.0
    e, ed = r1.e[:, 0], (r1.qd_ref - r1.qd)[:, 0]
    integ = np.cumsum(e) * L
    s = ed + lam * e + lam**2 / 2 * integ
    sdot = np.concatenate([[0.0], np.diff(s) / L])
    fis = paper_fis()
    expected = fis.evaluate(np.clip(s / 2.0, -1, 1), np.clip(sdot / 20.0, -1, 1))
    np.testing.assert_allclose(r1.k_fuzz[:, 0], expected, atol=1e-9)
    # and the gain multiplies the PID torque of the same sample
    pid = 30.0 * e + 1.0 * integ + 5.0 * ed
    np.testing.assert_allclose(r1.tau[:, 0], r1.k_fuzz[:, 0] * pid, rtol=1e-9, atol=1e-9)


def test_surface_table_is_close_to_the_exact_fis():
    from uvms.control.tuner import surface_table

    fis = paper_fis()
    tab = surface_table(fis)
    rng = np.random.default_rng(3)
    x = rng.uniform(-1, 1, size=(2000, 2))
    exact = fis.evaluate(x[:, 0], x[:, 1])
    approx = np.array([tab.fn(tab.data, row) for row in x])
    assert np.max(np.abs(exact - approx)) < 0.01
    # at the grid nodes the table is exact
    nodes = np.array([[-1.0, -1.0], [0.0, 0.0], [0.3, -0.5], [0.995, 0.5]])
    np.testing.assert_allclose(
        [tab.fn(tab.data, r) for r in nodes], fis.evaluate(nodes[:, 0], nodes[:, 1]), atol=1e-12
    )


def test_tde_time_constant_formula():
    assert tde_time_constant(0.001, 1723.0, 0.1) == pytest.approx(17.23, rel=1e-3)
    assert tde_time_constant(0.001, 1.0, 1.0) == 0.0
    assert tde_time_constant(0.001, 1.0, 2.5) == float("inf")


def test_pack_refuses_vectors_of_the_wrong_length():
    with pytest.raises(ConfigError, match=r"^controller.k_D"):
        TDC(L=0.001, M_bar=((1.0, 0.0), (0.0, 1.0)), k_D=(1.0,), k_P=(1.0, 1.0)).pack(2)
    with pytest.raises(ConfigError, match=r"^controller.M_bar"):
        TDC(L=0.001, M_bar=((1.0,),), k_D=(1.0, 1.0), k_P=(1.0, 1.0)).pack(2)


def test_parameter_validation_names_fields():
    with pytest.raises(ConfigError, match=r"^controller.M_bar\[2\]"):
        TDC.from_config({"M_bar": [1, 1, -1, 1]}, 4)
    with pytest.raises(ConfigError, match=r"^controller.L"):
        PID.from_config({"L": 2.0}, 4)
    with pytest.raises(ConfigError, match=r"^controller.model"):
        SMC.from_config({"model": "cad"}, 4)


def test_an_edited_fis_file_is_read_again(tmp_path):
    """The tuner's FIS cache is keyed by the file's content, not its path."""
    from importlib import resources

    from uvms.control.tuner import resolve_fis

    text = resources.files("uvms.fuzzy").joinpath("data/paper.fis").read_text(encoding="utf-8")
    path = tmp_path / "mine.fis"
    path.write_text(text)
    first = resolve_fis(str(path))
    assert resolve_fis(str(path)) is first  # unchanged: the cached system
    assert first.evaluate(0.0, 0.0) == paper_fis().evaluate(0.0, 0.0)
    # move the output range: the same path now names another system
    edited = text.replace("Range=[0 1]", "Range=[0 2]", 1)
    assert edited != text
    path.write_text(edited)
    second = resolve_fis(str(path))
    assert second is not first
    assert second.outputs[0].high == 2.0
