"""Coordinated resolution without communication (morphnav.navigation.coordination)."""

import math

import numpy as np
import pytest

from morphnav.navigation import MovingPointPlanner, Obstacle, StraightTrack
from morphnav.navigation.coordination import oriented_obstacle, resolution_senses

V = 51.44  # m/s, 100 kt


def vel(heading_deg, climb=0.0):
    h = math.radians(heading_deg)
    return np.array([V * math.cos(h), V * math.sin(h), climb])


GEOMETRIES = {  # name: (pA, vA, pB, vB)
    "head-on exact": ((0, 0, 150), vel(0), (2000, 0, 150), vel(180)),
    "head-on offset": ((0, 0, 150), vel(0), (2000, 3, 152), vel(180)),
    "crossing exact": ((0, 0, 150), vel(0), (1000, -1000, 150), vel(90)),
    "crossing offset": ((0, 0, 150), vel(0), (1000, -1030, 140), vel(90)),
    "overtaking exact": ((0, 0, 150), vel(0), (-600, 0, 150), 1.4 * vel(0)),
    "overtaking offset": ((0, 0, 150), vel(0), (-600, 2, 149), 1.4 * vel(0)),
    "climbing into": ((0, 0, 150), vel(0), (1500, 800, 120), vel(-150, 2.5)),
}


@pytest.mark.parametrize("name", GEOMETRIES)
def test_both_aircraft_choose_opposite_senses_from_the_same_geometry(name):
    pA, vA, pB, vB = (np.asarray(x, float) for x in GEOMETRIES[name])
    a = resolution_senses(pA, vA, pB, vB, "alpha", "bravo")
    b = resolution_senses(pB, vB, pA, vA, "bravo", "alpha")
    # each keeps the other on the opposite side of the world: the manoeuvres add up
    np.testing.assert_allclose(a.keep_h, -b.keep_h, atol=1e-12)
    assert a.keep_v == -b.keep_v
    assert a.t_cpa == pytest.approx(b.t_cpa) and not a.diverging
    if "exact" not in name:
        # a clear geometry: the other is kept on the side it is predicted to pass
        r = pB - pA
        v = vB - vA
        m = r + v * a.t_cpa
        if math.hypot(m[0], m[1]) > 1.0:
            assert a.keep_h @ m[:2] > 0
        if abs(m[2]) > 1.0:
            assert a.keep_v == np.sign(m[2])


def test_ties_follow_the_rules_of_the_air_and_the_identities():
    pA, vA, pB, vB = (np.asarray(x, float) for x in GEOMETRIES["head-on exact"])
    a = resolution_senses(pA, vA, pB, vB, "alpha", "bravo")
    # head-on: the north-bound keeps the other on its left (West), i.e. turns right
    np.testing.assert_allclose(a.keep_h, [0.0, -1.0], atol=1e-12)
    assert a.keep_v == -1  # "alpha" < "bravo": alpha climbs (keeps bravo below)
    pA, vA, pB, vB = (np.asarray(x, float) for x in GEOMETRIES["overtaking exact"])
    b = resolution_senses(pB, vB, pA, vA, "bravo", "alpha")
    # the overtaking one (faster, behind) keeps the overtaken on its left: passes right
    np.testing.assert_allclose(b.keep_h, [0.0, -1.0], atol=1e-12)
    # a 90 deg crossing with zero miss: each passes on the right of its relative
    # velocity (A's, v_A - v_B, points South-East: it keeps B South-West, on its left)
    pA, vA, pB, vB = (np.asarray(x, float) for x in GEOMETRIES["crossing exact"])
    c = resolution_senses(pA, vA, pB, vB, "alpha", "bravo")
    assert c.miss_h == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(c.keep_h, [-math.sqrt(0.5), -math.sqrt(0.5)], atol=1e-12)
    with pytest.raises(ValueError, match="own_id, other_id"):
        resolution_senses(pA, vA, pB, vB, "x", "x")


def plan_sides(pA, vA, mpA, pB, vB, mpB, coordinated):
    """Each aircraft's planned lateral and vertical displacement (world N, E, H) after 6 s,
    relative to flying straight on, with the other as a moving obstacle."""
    out = []
    for (p, v, mp, po, vo, names) in ((pA, vA, mpA, pB, vB, ("alpha", "bravo")),
                                      (pB, vB, mpB, pA, vA, ("bravo", "alpha"))):
        P, Vo = np.asarray(po, float), np.asarray(vo, float)
        if coordinated:
            s = resolution_senses(p, v, po, vo, *names)
            P, Vo = oriented_obstacle(po, vo, mp, v, s)
        ob = Obstacle.aircraft(P, Vo, 5.0, safety_lat=60.0, safety_lon=60.0, pct_lat=0.5)
        xi = math.atan2(v[1], v[0])
        track = StraightTrack(np.asarray(mp, float), xi)
        pl = MovingPointPlanner([ob], track, v_od=float(np.linalg.norm(v)),
                                phi_max=math.radians(45), gamma_rmax=math.radians(8),
                                dt=0.1, horizon=60)
        plan = pl.plan(mp, v, n=60)
        straight = np.asarray(mp, float) + 6.0 * np.asarray(v, float)
        out.append(plan.positions[-1] - straight)
    return out


def test_a_near_head_on_that_the_plain_field_resolves_towards_the_same_side_is_coordinated():
    # given a head-on with 2 m lateral offset, where the north-bound
    # aircraft's moving point leads it 5 m to the right (as in a turn): the planners see
    # the other on different sides of their own relative track
    pA, vA = np.array([0.0, 0.0, 150.0]), vel(0)
    pB, vB = np.array([1200.0, 2.0, 150.0]), vel(180)
    mpA, mpB = pA + np.array([0.0, 5.0, 0.0]), pB.copy()
    dA, dB = plan_sides(pA, vA, mpA, pB, vB, mpB, coordinated=False)
    # when each plans alone with the plain field, they swerve to the same side of the
    # world (East, over 100 m in 6 s): the manoeuvres cancel (the counterfactual)
    assert dA[1] > 100.0 and dB[1] > 100.0
    # when both use the coordination rule, they part: A West, B East
    dA, dB = plan_sides(pA, vA, mpA, pB, vB, mpB, coordinated=True)
    assert dA[1] < -100.0 and dB[1] > 100.0


def planned_track(p, v, po, vo, names, n=80):
    """Aircraft p's coordinated plan (8 s) against po, extended at its final velocity."""
    s = resolution_senses(p, v, po, vo, *names)
    P, Vo = oriented_obstacle(po, vo, p, v, s)
    ob = Obstacle.aircraft(P, Vo, 5.0, safety_lat=60.0, safety_lon=60.0, pct_lat=0.5)
    pl = MovingPointPlanner([ob], StraightTrack(np.asarray(p, float), math.atan2(v[1], v[0])),
                            v_od=float(np.linalg.norm(v)), phi_max=math.radians(45),
                            gamma_rmax=math.radians(8), dt=0.1, horizon=n)
    plan = pl.plan(p, v, n=n)
    t = np.arange(1, 301)[:, None] * 0.1
    return np.vstack([p, plan.positions, plan.positions[-1] + t * plan.velocities[-1]])


def straight(p, v, n=80):
    return np.asarray(p) + (np.arange(0, n + 301)[:, None] * 0.1) * np.asarray(v)


def miss(a, b):
    return float(np.min(np.hypot(*(a - b)[:, :2].T)))


COMPATIBLE = {  # geometries where both manoeuvring beats either alone
    "head-on offset": ((0, 0, 150), vel(0), (1000, 3, 152), vel(180)),
    "crossing, 10 s out": ((0, 0, 150), vel(0), (500, -515, 140), vel(90)),
    "crossing, 5 s out": ((0, 0, 150), vel(0), (250, -257, 140), vel(90)),
    "overtaking, 15 s out": ((0, 0, 150), vel(0), (-300, 2, 149), 1.4 * vel(0)),
    "climbing into": ((0, 0, 150), vel(0), (750, 400, 120), vel(-150, 2.5)),
}
# measured limits of the morphing field's far-range response (its along-track "braking"
# turns both aircraft towards a common course): both manoeuvring is worse than one alone
CANCELLING = {
    "crossing, 20 s out": ((0, 0, 150), vel(0), (1000, -1030, 140), vel(90)),
    "overtaking, 7 s out": ((0, 0, 150), vel(0), (-150, 2, 149), 1.4 * vel(0)),
}


def both_and_alone(geometry):
    pA, vA, pB, vB = (np.asarray(x, float) for x in geometry)
    a = planned_track(pA, vA, pB, vB, ("alpha", "bravo"))
    b = planned_track(pB, vB, pA, vA, ("bravo", "alpha"))
    return miss(a, b), miss(a, straight(pB, vB)), miss(straight(pA, vA), b), \
        miss(straight(pA, vA), straight(pB, vB))


@pytest.mark.parametrize("name", COMPATIBLE)
def test_planned_manoeuvres_add_up_in_head_on_crossing_and_overtaking_geometries(name):
    both, a_alone, b_alone, none = both_and_alone(COMPATIBLE[name])
    # the two coordinated plans together pass wider than either aircraft avoiding alone
    assert both > max(a_alone, b_alone) > none


@pytest.mark.xfail(strict=True, reason="known limit: the far-range field turns both "
                   "aircraft towards a common course (see the report of issue 12)")
@pytest.mark.parametrize("name", CANCELLING)
def test_known_cancelling_geometries(name):
    both, a_alone, b_alone, _ = both_and_alone(CANCELLING[name])
    assert both > max(a_alone, b_alone)


def test_reflection_keeps_the_lateral_geometry_and_only_changes_the_side():
    p, v = np.array([800.0, 40.0, 160.0]), vel(180)
    mp, mpv = np.zeros(3) + [0, 0, 150.0], vel(0)
    s = resolution_senses(mp, mpv, p, v, "a", "b")
    s = s._replace(keep_h=np.array([0.0, -1.0]), keep_v=-1)  # ask for the other side
    P, Vo = oriented_obstacle(p, v, mp, mpv, s)
    np.testing.assert_allclose(P, [800.0, -40.0, 140.0])
    np.testing.assert_allclose(Vo, v)
    # already on the asked side: unchanged
    s = s._replace(keep_h=np.array([0.0, 1.0]), keep_v=1)
    np.testing.assert_allclose(oriented_obstacle(p, v, mp, mpv, s)[0], p)
