"""Solver back-ends on the same problem, and what their statuses mean.

- The RTI step through ``casadi.conic('hpipm')`` (``rti_impl="conic"``) is the step of
  ``sqpmethod`` with one iteration (``rti_impl="sqpmethod"``), to rounding; both report
  ``"rti"`` with the solver's own status kept in ``raw_status``. The one-call RTI (default
  ``rti_impl="fused"``: the QP data and hpipm generated as one C function) is the conic's
  step to the last bit, with the same hpipm flags.
- The converged modes (fatrop, IPOPT) agree on the solution and report ``"solved"``.
- A step that is not finite or leaves the bounds is ``"failed: <reason>"``.
"""

from __future__ import annotations

import numpy as np
import pytest

from morphnav.control import NMPCSettings, SolverSettings
from morphnav.control.backends import (
    FatropBackend,
    FusedRTIBackend,
    IpoptBackend,
    RTIBackend,
    SqpRTIBackend,
    _step_check,
)
from nmpc_harness import Track, controller, initial_state, simulate


@pytest.fixture(scope="module")
def problem():
    """A warm-started RTI problem from a closed loop (the controller's last one)."""
    ctrl = controller(NMPCSettings())
    track = Track()
    simulate(ctrl, track, initial_state(ctrl, track, 30.0, 10.0), 2.0)
    return ctrl, tuple(np.copy(v) for v in ctrl.last_problem)


def test_conic_rti_is_the_sqpmethod_step(problem):
    ctrl, prob = problem
    conic = RTIBackend(ctrl.ocp, SolverSettings(rti_impl="conic"))
    sqp = SqpRTIBackend(ctrl.ocp, SolverSettings(rti_impl="sqpmethod"))
    a = conic.solve(*prob)
    b = sqp.solve(*prob)
    assert a.status == "rti" and a.success and a.raw_status == "hpipm: success"
    assert a.iterations == 1 and a.qp_iterations >= 1
    assert b.status == "rti" and b.success and b.raw_status == "Maximum_Iterations_Exceeded"
    np.testing.assert_allclose(a.w, b.w, atol=1e-9)
    # no state kept between calls: another problem in between changes nothing
    w0, lg0, lx0, lbw, ubw, P = prob
    other = P.copy()
    other[0:3] += np.array([[0.0], [30.0], [10.0]])      # moving points 30 m east, 10 m up
    d = conic.solve(w0, lg0, lx0, lbw, ubw, other)
    np.testing.assert_allclose(d.w, sqp.solve(w0, lg0, lx0, lbw, ubw, other).w, atol=1e-9)
    assert np.abs(d.w - a.w).max() > 1.0
    c = conic.solve(*prob)
    np.testing.assert_array_equal(a.w, c.w)


@pytest.mark.parametrize("qp_max_iter", [20, 2], ids=["converged", "iteration_limit"])
def test_one_call_rti_is_the_conic_step_to_the_last_bit(problem, qp_max_iter):
    """The default back-end: one compiled call per step, the same step, multipliers and
    hpipm flag as the two-call conic, on a warm problem, a cold one (the controls held, the
    multipliers zero) and with hpipm stopped at its iteration limit (``rti_inexact``: the
    step is still applied, which CasADi's generated hpipm call alone would turn into an
    evaluation error)."""
    ctrl, prob = problem
    assert isinstance(ctrl.backend, FusedRTIBackend)
    s = SolverSettings(qp_max_iter=qp_max_iter)
    fused, conic = FusedRTIBackend(ctrl.ocp, s), RTIBackend(ctrl.ocp, s)
    w0, lg0, lx0, lbw, ubw, P = prob
    X, U = ctrl.ocp.unpack(w0)
    cold = (ctrl.ocp.pack(X, np.tile(U[0], (ctrl.ocp.N, 1))), lg0 * 0, lx0 * 0, lbw, ubw, P)
    flags = set()
    for p in (prob, cold, prob):  # a fresh back-end's first call, and calls in between
        a, b = fused.solve(*p), conic.solve(*p)
        assert (b.status, b.raw_status, b.qp_iterations) == (a.status, a.raw_status,
                                                              a.qp_iterations)
        np.testing.assert_array_equal(a.w, b.w)
        np.testing.assert_array_equal(a.lam_g, b.lam_g)
        np.testing.assert_array_equal(a.lam_x, b.lam_x)
        flags.add(a.raw_status)
    if qp_max_iter == 2:
        assert "hpipm: max_iter" in flags
        assert a.status == "rti_inexact" and a.success and a.qp_iterations == 2
    else:
        assert flags == {"hpipm: success"}


def test_one_call_rti_falls_back_on_the_two_call_conic_when_it_cannot_be_built(
        problem, monkeypatch):
    from morphnav.control import backends

    ctrl, prob = problem
    monkeypatch.setattr(backends, "_QP_FAIL", "code CasADi does not generate")
    with pytest.warns(UserWarning, match="one-call RTI unavailable.*not recognised"):
        be = backends.make_backend(ctrl.ocp, SolverSettings())
    assert type(be) is RTIBackend
    np.testing.assert_array_equal(be.solve(*prob).w, ctrl.backend.solve(*prob).w)


def test_converged_modes_agree(problem):
    """fatrop (plain and compiled: the compiled object is cached on disk, shared with the
    benchmark's headline case; about a minute to build when the cache is empty) and IPOPT
    converge to the same solution."""
    ctrl, (w0, lg0, lx0, lbw, ubw, P) = problem
    sols = {}
    for name, cls, jit in (("fatrop", FatropBackend, False), ("fatrop_jit", FatropBackend, True),
                           ("ipopt", IpoptBackend, False)):
        mode = name.removesuffix("_jit")
        be = cls(ctrl.ocp, SolverSettings(mode=mode, jit=jit))
        r = be.solve(w0, lg0 * 0, lx0 * 0, lbw, ubw, P)
        assert r.success and r.status == "solved", (name, r.raw_status)
        sols[name] = r.w
    np.testing.assert_allclose(sols["fatrop_jit"], sols["fatrop"], atol=1e-6)
    X_f, U_f = ctrl.ocp.unpack(sols["fatrop"])
    X_i, U_i = ctrl.ocp.unpack(sols["ipopt"])
    np.testing.assert_allclose(U_f, U_i, atol=1e-4)
    np.testing.assert_allclose(X_f[:, 9:12], X_i[:, 9:12], atol=1e-3)


def test_step_check_reasons():
    s = SolverSettings()
    lb, ub = -np.ones(3), np.ones(3)
    assert _step_check(s, np.zeros(3), lb, ub) is None
    assert _step_check(s, np.array([0.0, np.nan, 0.0]), lb, ub) == "non_finite_step"
    assert _step_check(s, np.array([0.0, 1.0 + 2 * s.step_bound_tol, 0.0]), lb, ub) \
        == "step_out_of_bounds"
    free = np.full(3, np.inf)
    assert _step_check(s, np.array([0.0, 1e7, 0.0]), -free, free) == "step_out_of_bounds"


@pytest.mark.parametrize("rate_limits", [None, (0.1, 0.5, 0.5, 0.2)], ids=["plain", "rates"])
def test_stagewise_qp_matches_whole_horizon_derivatives(rate_limits):
    """The RTI's QP data (one SX function per stage, blocks placed at the MX level) equals
    differentiating the whole-horizon NLP graph."""
    import casadi as ca

    from morphnav.control import LimitSettings
    from morphnav.control.ocp import TrackingOCP

    ctrl = controller(NMPCSettings())
    s = NMPCSettings(horizon=4, limits=LimitSettings(rate_limits=rate_limits))
    ocp = TrackingOCP(ctrl.airframe, s, model=ctrl.model)
    rng = np.random.default_rng(3)
    X = np.tile(np.concatenate([ctrl.trim.state, np.zeros(ocp.nX - 12)]), (ocp.N + 1, 1))
    X += rng.normal(size=X.shape) * 0.01
    U = np.tile(ctrl.trim.controls, (ocp.N, 1)) + rng.normal(size=(ocp.N, 4)) * 0.01
    w = ocp.pack(X, U)
    n = ctrl.ocp.N + 1
    P = ctrl.parameters(np.array([-5.0, 0, 0]), np.outer(np.arange(n) * 5.0, [1, 0.1, 0.05]),
                        np.tile([50.0, 5.0, 2.5], (n, 1)), 50.0)[:, :ocp.N + 1]
    lbw, ubw = ocp.bounds(X[0])
    new = ocp.qp_function()(w, P, lbw, ubw)
    ref = ocp.qp_function_reference()(w, P, lbw, ubw)
    for name, a, b in zip(ocp.qp_function().name_out(), new, ref, strict=True):
        a, b = np.array(ca.densify(a)), np.array(ca.densify(b))
        fin = np.isfinite(b)
        assert (np.isfinite(a) == fin).all(), name
        np.testing.assert_allclose(a[fin], b[fin], atol=1e-9, rtol=1e-12, err_msg=name)
