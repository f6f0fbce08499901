"""The velocity-obstacle baseline (morphnav.navigation.velocity_obstacle)."""

import math

import numpy as np
import pytest

from morphnav.campaign.dispersions import unmitigated
from morphnav.navigation import Obstacle, StraightTrack
from morphnav.navigation.apf import ApfPlanner
from morphnav.navigation.obstacles import ObstacleSet
from morphnav.navigation.velocity_obstacle import VelocityObstaclePlanner, entry_times
from morphnav.simulation.closed_loop import ClosedLoop
from morphnav.simulation.scenario import ScenarioError, scenario_from_dict

V = 50.0
TRACK = StraightTrack((0.0, 0.0, 150.0), 0.0)
FLIGHT = dict(v_od=V, phi_max=math.radians(45), gamma_rmax=math.radians(8), dt=0.1,
              horizon=20)


def sphere(north=1000.0, east=0.0, height=150.0, velocity=(0.0, 0.0, 0.0)):
    # protected zone: sigma = 2 x 50 m = 100 m
    ob = Obstacle.sphere((north, east, height), 50.0, safety=2.0)
    if any(velocity):
        ob = Obstacle.aircraft((north, east, height), velocity, 50.0, safety_lat=2.0,
                               safety_lon=2.0)
    return ob


def times(ob, p, v, t=0.0):
    e, leave = entry_times(ObstacleSet([ob]), p, t, np.atleast_2d(v))
    return float(e[0, 0]), float(leave[0, 0])


def test_a_line_through_a_sphere_enters_and_leaves_at_the_chord_ends():
    # given a static zone of radius 100 m, 1000 m ahead, and lines offset b from its centre
    ob = sphere()
    for b in (0.0, 30.0, 99.0):
        # then the entry and exit are the chord's ends, (D -+ sqrt(R^2 - b^2)) / v
        half = math.sqrt(100.0 ** 2 - b ** 2)
        e, leave = times(ob, (0.0, b, 150.0), (V, 0.0, 0.0))
        assert e == pytest.approx((1000.0 - half) / V, rel=1e-12)
        assert leave == pytest.approx((1000.0 + half) / V, rel=1e-12)
    # a line that passes wide, flies away, or was inside only in the past never enters
    assert times(ob, (0.0, 101.0, 150.0), (V, 0.0, 0.0)) == (math.inf, math.inf)
    assert times(ob, (0.0, 0.0, 150.0), (-V, 0.0, 0.0)) == (math.inf, math.inf)
    assert times(ob, (1200.0, 0.0, 150.0), (V, 0.0, 0.0)) == (math.inf, math.inf)
    # inside now: entry 0, exit when the line leaves
    e, leave = times(ob, (950.0, 0.0, 150.0), (V, 0.0, 0.0))
    assert e == 0.0 and leave == pytest.approx(150.0 / V)


def test_the_relative_velocity_decides_not_the_line_of_sight():
    # given an intruder 1000 m ahead closing head-on at 30 m/s: the closure is 80 m/s
    ob = sphere(velocity=(-30.0, 0.0, 0.0))
    assert times(ob, (0.0, 0.0, 150.0), (V, 0.0, 0.0))[0] == pytest.approx(900.0 / 80.0)
    # given one 1000 m ahead and 1000 m right, flying West at V: on a collision course
    # with a Northbound point (they meet at (1000, 0) at 20 s), though it is 45 deg off
    # the nose; the same obstacle standing still is never met
    crossing = sphere(east=1000.0, velocity=(0.0, -V, 0.0))
    e, _ = times(crossing, (0.0, 0.0, 150.0), (V, 0.0, 0.0))
    # |(1000 - 50 t, 1000 - 50 t)| = 100 m, so t = 20 - 100 / (50 sqrt 2)
    assert e == pytest.approx(20.0 - 100.0 / (V * math.sqrt(2.0)), rel=1e-12)
    assert times(sphere(east=1000.0), (0.0, 0.0, 150.0), (V, 0.0, 0.0))[0] == math.inf
    # at t = 4 s the moving obstacle has flown 200 m West: the entry comes 4 s sooner
    e4, _ = times(crossing, (200.0, 0.0, 150.0), (V, 0.0, 0.0), t=4.0)
    assert e4 == pytest.approx(e - 4.0, rel=1e-12)


def test_a_column_below_its_roof_and_a_ridge_about_its_axis():
    col = Obstacle.column((1000.0, 0.0, 0.0), 50.0, safety=2.0, roof_height=300.0)
    # level below the roof: enters the 100 m cylinder at (1000 - 100) / v
    assert times(col, (0.0, 0.0, 150.0), (V, 0.0, 0.0))[0] == pytest.approx(18.0)
    # level above the roof: never
    assert times(col, (0.0, 0.0, 350.0), (V, 0.0, 0.0))[0] == math.inf
    # descending from above: enters when below the roof and inside the circle, whichever
    # comes later (here the roof, 100 m down at 10 m/s: 10 s > 18 s? no: the circle)
    v = np.array([V, 0.0, -10.0])
    assert times(col, (0.0, 0.0, 400.0), v)[0] == pytest.approx(18.0)
    # descending 10 m/s from 550 m: below the roof only after 25 s, inside the circle from
    # 18 s to 22 s: never inside both
    assert times(col, (0.0, 0.0, 550.0), v)[0] == math.inf
    # a ridge across the track (axis East-West), its axis 100 m up, zone radius 2 x 40 m
    ridge = Obstacle.ridge((1000.0, 0.0, 100.0), 40.0, axis_heading=math.pi / 2, safety=2.0)
    assert times(ridge, (0.0, 0.0, 100.0), (V, 0.0, 0.0))[0] == pytest.approx(920.0 / V)
    # flying along it, 100 m beside its axis: never
    assert times(ridge, (1100.0, -500.0, 100.0), (0.0, V, 0.0))[0] == math.inf
    # 60 m above the axis, flying across: the chord of the 80 m circle at 60 m
    half = math.sqrt(80.0 ** 2 - 60.0 ** 2)
    assert times(ridge, (0.0, 0.0, 160.0), (V, 0.0, 0.0))[0] == pytest.approx(
        (1000.0 - half) / V)


@pytest.mark.parametrize("distance", [300.0, 600.0, 1000.0])
def test_the_choice_leaves_the_collision_cone_by_its_half_angle(distance):
    # given a static zone of radius R = 100 m straight ahead, level candidates every 1 deg
    ob = sphere(north=distance)
    pl = VelocityObstaclePlanner([ob], TRACK, **FLIGHT, lookahead=60.0,
                                 heading_step=math.radians(1.0), n_flight_paths=1)
    xi, ga, cost, _, stuck = pl.steer(np.array([0.0, 0.0, 150.0]), 0.0, 0.0, 0.0,
                                      (1.0, 0.0, 0.0))
    # then the chosen heading is the first candidate outside the cone asin(R / D)
    half = math.asin(100.0 / distance)
    assert ga == 0.0 and not stuck and cost > 0.0
    assert half < abs(xi) < half + math.radians(1.0) + 1e-12
    # and with a look-ahead shorter than the time to the zone, nothing is in conflict
    short = VelocityObstaclePlanner([ob], TRACK, **FLIGHT,
                                    lookahead=0.9 * (distance - 100.0) / V)
    assert short.steer(np.array([0.0, 0.0, 150.0]), 0.0, 0.0, 0.0, (1.0, 0.0, 0.0))[:2] \
        == (0.0, 0.0)


def test_of_two_equal_sides_the_one_already_taken_is_kept():
    ob = sphere()
    pl = VelocityObstaclePlanner([ob], TRACK, **FLIGHT, n_flight_paths=1)
    p = np.array([0.0, 0.0, 150.0])
    left = pl.steer(p, 0.0, math.radians(-3.0), 0.0, (1.0, 0.0, 0.0))[0]
    right = pl.steer(p, 0.0, math.radians(3.0), 0.0, (1.0, 0.0, 0.0))[0]
    assert left < 0.0 < right and left == pytest.approx(-right)


def test_with_no_obstacle_it_follows_the_trajectory_field_as_the_apf_does():
    p, v = (-200.0, 80.0, 170.0), (40.0, 20.0, 3.0)
    vo = VelocityObstaclePlanner([], TRACK, **FLIGHT).plan(p, v, t0=1.0)
    apf = ApfPlanner([], TRACK, **FLIGHT).plan(p, v, t0=1.0)
    for a, b in zip(vo, apf, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_the_planned_points_keep_the_turn_and_climb_limits_and_clear_the_zone():
    # given an intruder head-on, 1500 m away, closing at 100 m/s
    ob = sphere(north=1500.0, velocity=(-V, 0.0, 0.0))
    pl = VelocityObstaclePlanner([ob], TRACK, **FLIGHT)
    plan = pl.plan((0.0, 0.0, 150.0), (V, 0.0, 0.0), n=200)
    dxi = np.diff(np.concatenate([[0.0], plan.headings]))
    dxi = (dxi + math.pi) % (2 * math.pi) - math.pi
    assert np.abs(dxi).max() <= pl.dxi_max + 1e-12
    assert np.abs(plan.flight_paths).max() <= pl.gamma_rmax + 1e-12
    np.testing.assert_allclose(np.linalg.norm(plan.velocities, axis=1), V, rtol=1e-12)
    # then the points stay out of the protected zone (100 m) of the intruder as it flies
    rel = plan.positions - (np.array([1500.0, 0.0, 150.0])
                            + np.outer(plan.times, [-V, 0.0, 0.0]))
    assert np.linalg.norm(rel, axis=1).min() > 100.0


def test_bad_settings_name_the_field():
    for kw, field in (({"lookahead": -1.0}, "lookahead"), ({"heading_step": 0.0},
                      "heading_step"), ({"n_flight_paths": 0}, "n_flight_paths")):
        with pytest.raises(ValueError, match=field):
            VelocityObstaclePlanner([], TRACK, **FLIGHT, **kw)


def scenario(method="vo", **planner):
    return {"name": "column", "seed": 5, "timing": {"duration": "26 s"},
            "obstacles": [{"name": "column", "shape": "column",
                           "position": ["2500 ft", "10 ft", "0 ft"], "radius": "50 ft",
                           "sigma_lat": "1.4 * 50 ft", "pct_lat": 1.0, "pct_lon": 0.0}],
            "aircraft": [{"name": "uas", "airframe": "meridian",
                          "initial": {"position": ["0 ft", "0 ft", "500 ft"],
                                      "airspeed": "100 kt", "heading": "0 deg"},
                          "planner": {"v_od": "100 kt", "phi_max": "45 deg",
                                      "gamma_max": "8 deg", "method": method, **planner},
                          "trajectories": [{"point": ["0 ft", "0 ft", "500 ft"],
                                            "heading": "0 deg", "xi_app_max": "45 deg",
                                            "k_xi": "0.01 / ft", "gamma_app_max": "8 deg",
                                            "k_gamma": "0.005 / ft"}]}]}


def test_a_lookahead_is_for_the_velocity_obstacle_only():
    sc = scenario_from_dict(scenario(lookahead="15 s"))
    assert sc.aircraft[0].planner.lookahead == pytest.approx(15.0)
    with pytest.raises(ScenarioError, match="lookahead"):
        scenario_from_dict(scenario("morphing", lookahead="15 s"))
    with pytest.raises(ScenarioError, match="lookahead"):
        scenario_from_dict(scenario(lookahead="-3 s"))


def test_flown_by_the_nmpc_it_clears_the_column_the_aircraft_would_hit():
    # given the column 10 ft beside the track (the single-obstacle campaign's)
    loop = ClosedLoop(scenario_from_dict(scenario(lookahead="15 s")))
    assert isinstance(loop.craft[0].planner, VelocityObstaclePlanner)
    assert loop.craft[0].planner.lookahead == pytest.approx(15.0)
    res = loop.run()
    # then it flies the whole run without touching it, where the same aircraft with
    # avoidance off flies into it
    assert res.status == "completed"
    assert res.safety.clearance[0, 0] > 0.0
    off = ClosedLoop(scenario_from_dict(unmitigated(scenario()))).run()
    assert off.status == "collision"


def test_with_no_free_velocity_the_point_steers_out_by_the_rule_not_straight_on():
    # given a point 20 m inside a 100 m zone, flying at its centre
    ob = sphere()
    pl = VelocityObstaclePlanner([ob], TRACK, **FLIGHT, n_flight_paths=1)
    p = np.array([920.0, 0.0, 150.0])
    xi, _, cost, _, stuck = pl.steer(p, 0.0, 0.0, 0.0, (1.0, 0.0, 0.0))
    # then every candidate is in conflict (stuck), and the choice is the one leaving
    # soonest: straight back out, away from the centre
    assert stuck and cost == 1.0
    assert abs(abs(xi) - math.pi) < 1e-9
    # and the plan turns towards it at the turn limit instead of holding its course
    plan = pl.plan(p, (V, 0.0, 0.0), n=3)
    assert plan.stuck.all()
    np.testing.assert_allclose(np.abs(plan.headings), pl.dxi_max * np.arange(1, 4),
                               rtol=1e-9)
