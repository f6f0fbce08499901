"""The classic artificial potential field baseline (morphnav.navigation.apf)."""

import math

import numpy as np
import pytest

from morphnav.navigation import MovingPointPlanner, Obstacle, StraightTrack
from morphnav.navigation.apf import ApfPlanner, influence, repulsive_force, repulsive_potential
from morphnav.navigation.obstacles import ObstacleSet

OBSTACLES = {
    "sphere": Obstacle.sphere((500.0, 0.0, 150.0), 20.0, safety=4.0),
    "ellipsoid": Obstacle.ellipsoid((500.0, 0.0, 150.0), 30.0, 10.0, safety_lat=3.0,
                                    safety_lon=6.0),
    "column": Obstacle.column((500.0, 0.0, 0.0), 25.0, safety=3.0, roof_height=300.0),
    "ridge": Obstacle.ridge((500.0, 0.0, 100.0), 40.0, axis_heading=math.pi / 2, safety=3.0),
    "aircraft": Obstacle.aircraft((500.0, 0.0, 150.0), (-50.0, 5.0, 1.0), 5.0,
                                  safety_lat=60.0, safety_lon=60.0),
}
POINTS = [(470.0, 20.0, 160.0), (540.0, -30.0, 140.0), (455.0, 5.0, 170.0)]


@pytest.mark.parametrize("kind", OBSTACLES)
def test_the_repulsive_force_is_minus_the_gradient_of_khatibs_potential(kind):
    # given an obstacle (moving ones at t = 1.5 s) and points inside its influence
    ob = OBSTACLES[kind]
    t = 1.5 if kind == "aircraft" else 0.0
    h = 1e-4
    for p in POINTS:
        p = np.array(p)
        assert repulsive_potential([ob], p, t)[0] > 0.0
        # then F = -grad U, by central finite differences
        fd = np.array([(repulsive_potential([ob], p + h * e, t)[0]
                        - repulsive_potential([ob], p - h * e, t)[0]) / (2 * h)
                       for e in np.eye(3)])
        np.testing.assert_allclose(repulsive_force([ob], p, t)[:, 0], -fd, rtol=1e-5,
                                   atol=1e-9)


def test_on_a_sphere_axis_the_force_is_the_textbook_one():
    ob = OBSTACLES["sphere"]
    rho0, eta = influence(ObstacleSet([ob]))
    assert rho0[0] == pytest.approx(80.0)  # the avoidance radius sigma = 4 * 20 m
    for rho in (5.0, 20.0, 40.0, 79.0, 81.0, 200.0):
        p = np.array([500.0 - 20.0 - rho, 0.0, 150.0])  # rho from the surface, to the South
        F = repulsive_force([ob], p)[:, 0]
        want = eta[0] * (1 / rho - 1 / 80.0) / rho ** 2 if rho <= 80.0 else 0.0
        np.testing.assert_allclose(F, [-want, 0.0, 0.0], rtol=1e-12, atol=1e-15)
    # unit repulsion (the attraction's size) at half the influence distance
    assert np.linalg.norm(repulsive_force([ob], np.array([440.0, 0.0, 150.0]))) == \
        pytest.approx(1.0)


def planners(ob, cls):
    track = StraightTrack((0.0, 0.0, 150.0), 0.0)
    return cls([ob], track, v_od=51.44, phi_max=math.radians(45),
               gamma_rmax=math.radians(8), dt=0.1, horizon=20)


def test_the_apf_planner_passes_an_offset_obstacle_with_the_same_limits():
    ob = Obstacle.sphere((500.0, 10.0, 150.0), 20.0, safety=4.0)
    pl = planners(ob, ApfPlanner)
    plan = pl.plan((0.0, 0.0, 150.0), (51.44, 0.0, 0.0), n=200)
    clear = ObstacleSet([ob]).signed_distance(plan.positions)[:, 0]
    assert clear.min() > 0.0 and plan.positions[-1, 0] > 600.0
    # the same turn limit (30) and speed as the morphing planner
    dxi = np.abs(np.diff(np.unwrap(plan.headings)))
    assert dxi.max() <= pl.dxi_max + 1e-12
    np.testing.assert_allclose(np.linalg.norm(plan.velocities, axis=1), 51.44)


def test_against_a_closing_aircraft_the_apf_reacts_only_inside_its_influence_distance():
    # given an aircraft head-on, 2 km away, closing at 200 kt, 3 m off the track
    ob = Obstacle.aircraft((2000.0, 3.0, 150.0), (-51.44, 0.0, 0.0), 5.0, safety_lat=60.0,
                           safety_lon=60.0)
    first, miss = {}, {}
    for cls in (ApfPlanner, MovingPointPlanner):
        plan = planners(ob, cls).plan((0.0, 0.0, 150.0), (51.44, 0.0, 0.0), n=300)
        other = np.array([2000.0 - 51.44 * plan.times, np.full(300, 3.0), np.full(300, 150.0)]).T
        dist = np.linalg.norm(plan.positions - other, axis=1)
        first[cls] = dist[np.argmax(np.abs(plan.positions[:, 1]) > 1.0)]
        miss[cls] = dist.min()
    # then the classic field, blind to the relative velocity, turns only once the
    # aircraft is within rho0 = 300 m and passes it inside 500 ft; the morphing field,
    # stretched ahead of the closing aircraft, turns at once and passes outside it
    assert first[ApfPlanner] < 300.0 and miss[ApfPlanner] < 152.4
    assert first[MovingPointPlanner] > 1500.0 and miss[MovingPointPlanner] > 152.4


def test_moving_obstacles_set_per_plan_are_avoided_with_the_fixed_ones():
    # given a fixed sphere and an aircraft given as a moving obstacle
    track = StraightTrack((0.0, 0.0, 150.0), 0.0, 0.0, math.radians(45), 0.01 / 0.3048,
                          math.radians(8), 0.005 / 0.3048)
    kw = dict(v_od=50.0, phi_max=math.radians(45), gamma_rmax=math.radians(8), dt=0.1,
              horizon=40)
    fixed, other = [OBSTACLES["sphere"]], OBSTACLES["aircraft"]
    rows = ApfPlanner(fixed, track, **kw)
    rows.set_moving([other])
    packed = ApfPlanner(fixed + [other], track, **kw)
    start, v0 = np.array([300.0, 0.0, 150.0]), np.array([50.0, 0.0, 0.0])
    # then the plan is that of both packed together, and dropping the moving one
    # leaves the fixed field alone
    np.testing.assert_array_equal(rows.plan(start, v0).positions,
                                  packed.plan(start, v0).positions)
    rows.set_moving(())
    np.testing.assert_array_equal(rows.plan(start, v0).positions,
                                  ApfPlanner(fixed, track, **kw).plan(start, v0).positions)
    assert rows.obstacles.n == 1
