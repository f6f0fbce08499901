"""Constant wind and sums of wind models."""

import numpy as np
import pytest

from morphnav.wind import ConstantWind, DrydenTurbulence, WindFront, WindModel, WindSum


def test_constant_wind():
    w = ConstantWind(1.0, -2.0, 0.5)
    assert isinstance(w, WindModel)
    assert np.array_equal(w.velocity(3.0, np.array([1e3, 2e3, -100.0])), [1.0, -2.0, 0.5])
    assert np.array_equal(w.velocity_many(0.0, np.zeros((4, 3))), np.tile([1.0, -2.0, 0.5],
                                                                          (4, 1)))
    # returned arrays are copies
    v = w.velocity(0.0, np.zeros(3))
    v[0] = 99.0
    assert w.velocity(0.0, np.zeros(3))[0] == 1.0
    with pytest.raises(ValueError, match="east"):
        ConstantWind(0.0, float("nan"), 0.0)


def _models(seed=7):
    return [
        ConstantWind(3.0, 1.0, 0.0),
        WindFront.paper_eq32(),
        DrydenTurbulence(80.0, intensity="moderate", seed=seed, airspeed_mps=40.0,
                         heading_rad=0.3),
    ]


def test_sum_equals_sum_of_velocities_along_a_path():
    parts = _models()
    total = WindSum(_models())
    assert len(total.components) == 3
    p = np.array([0.0, 60.0, -80.0])
    vel = np.array([0.0, 40.0, 0.0])  # flying East through the front
    dt = 0.1
    for k in range(300):
        t = k * dt
        expect = sum(m.velocity(t, p) for m in parts)
        assert np.allclose(total.velocity(t, p), expect, atol=1e-12)
        total.advance(dt, p, 40.0)
        for m in parts:
            m.advance(dt, p, 40.0)
        p = p + vel * dt
    # the path crossed the front: its component reached the wind behind it
    assert parts[1].velocity(t, p)[1] > 0.0


def test_plus_operator_flattens_and_sum_builtin():
    a, b, c = _models()
    s = a + b + c
    assert isinstance(s, WindSum)
    assert s.components == [a, b, c]
    s2 = sum([a, b, c])
    assert isinstance(s2, WindSum) and s2.components == [a, b, c]


def test_sum_reset_replays_turbulence():
    s = WindSum(_models(seed=11))
    p = np.array([0.0, 0.0, -80.0])
    first = []
    for _ in range(50):
        first.append(s.velocity(0.0, p))
        s.advance(0.05, p, 40.0)
    s.reset()
    second = []
    for _ in range(50):
        second.append(s.velocity(0.0, p))
        s.advance(0.05, p, 40.0)
    assert np.array_equal(np.array(first), np.array(second))
    assert np.ptp(np.array(first)[:, 2]) > 0.0  # the turbulence moved


def test_velocity_many_of_sum():
    a, b, c = _models()
    s = a + b + c
    pts = np.random.default_rng(1).normal(scale=100.0, size=(10, 3))
    many = s.velocity_many(4.0, pts)
    assert np.allclose(many, [s.velocity(4.0, p) for p in pts])


def test_sum_validation():
    with pytest.raises(ValueError, match="components"):
        WindSum([])
    with pytest.raises(ValueError, match=r"components\[1\]"):
        WindSum([ConstantWind(), "not a wind"])


def test_a_sums_interval_velocities_are_its_step_by_step_velocities():
    # given constant wind plus two seeded turbulences, and a copy of the same
    def make():
        return (ConstantWind(3.0, -2.0, 0.5)
                + DrydenTurbulence(150.0, seed=4, airspeed_mps=50.0)
                + DrydenTurbulence(150.0, seed=5, airspeed_mps=50.0))

    a, b = make(), make()
    p = np.array([0.0, 0.0, -150.0])
    per_step = []
    for _ in range(7):
        per_step.append(a.velocity(0.0, p))
        a.advance(0.01, p, 50.0)
    # when the interval's winds are asked at once: the same numbers to the last bit
    np.testing.assert_array_equal(b.velocities(7, 0.01, 50.0), np.array(per_step))
    # and a sum holding a position-dependent wind (a front) has none, advancing nothing
    c = make() + WindFront(0.0, np.zeros(3), np.array([5.0, 0.0, 0.0]), 100.0, 50.0, 0.0)
    assert c.velocities(3, 0.01, 50.0) is None
    # (before the front the sum is the fresh turbulence's: no state was advanced)
    np.testing.assert_array_equal(c.velocity(0.0, p), make().velocity(0.0, p))
