"""Benchmark: plan one horizon of 20 moving points among 1, 10, 100 and 1,000 obstacles.

Compares the vectorised planner (``MovingPointPlanner``, fused NumPy kernel) with the
straightforward per-obstacle loop (``backend="loop"``, :mod:`morphnav.navigation.reference`)
in the same run, on the same scenes, and checks that both plan the same points.

Scene: obstacles spread over a 3 km x 1 km x 100 m box ahead of the moving point (90 %
fixed spheres / columns / ellipsoids, 10 % moving aircraft), so that every obstacle is
evaluated at every step (there is no culling).

Moving aircraft updated at every plan (the closed loop's mutual avoidance): a static set
(none, as in the head-on encounter, or the 10-obstacle scene) plus 1 or 4 other aircraft
re-predicted at every plan, planned from a moving point flown plan by plan. Compares
giving the aircraft as moving rows (``set_moving``: the static set stays packed) with
packing everything afresh at every plan (``set_obstacles(static + aircraft)``, the general
path the closed loop used before), in the same run, and checks that both plan the same
points. Both times include building the aircraft obstacles, as the closed loop does.

The baseline planners (docs/baselines.md) on the same scenes of 1, 10 and 100 obstacles:
the classic potential field (``ApfPlanner``) and the velocity obstacle
(``VelocityObstaclePlanner``, 438 candidate velocities per point), ms per horizon and
their ratio to the morphing planner's measured in the same run (``baseline_ms_per_horizon``,
``baseline_ratio``).

Usage: ``python benchmarks/planner.py [--json] [--repeat N]``. ``--json`` prints one JSON
object with ``ms_per_horizon`` and ``loop_ms_per_horizon`` keyed by the obstacle count
(as strings), ``speedup``, ``max_position_difference_m``, the moving-aircraft figures
``moving_ms_per_plan``, ``moving_packed_ms_per_plan``, ``moving_speedup`` and
``moving_max_position_difference_m`` keyed by ``"static+aircraft"`` (e.g. ``"0+1"``), and
the targets.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time

import numpy as np

from morphnav.navigation import Obstacle, StraightTrack
from morphnav.navigation.apf import ApfPlanner
from morphnav.navigation.planner import MovingPointPlanner
from morphnav.navigation.velocity_obstacle import VelocityObstaclePlanner

FT = 0.3048
V_OD = 100 * 0.514444
COUNTS = (1, 10, 100, 1000)
MOVING = ((0, 1), (0, 4), (10, 1), (10, 4))  # (static obstacles, moving aircraft)
BASELINES = {"apf": ApfPlanner, "vo": VelocityObstaclePlanner}
BASELINE_COUNTS = (1, 10, 100)


def scene(n: int, seed: int = 0) -> list[Obstacle]:
    rng = np.random.default_rng(seed)
    obs = []
    for i in range(n):
        p = rng.uniform([150.0, -500.0, 50.0], [3000.0, 500.0, 150.0])
        if i == 0:
            p = np.array([400.0, 10.0, 100.0])  # one obstacle near the path in every scene
        k = i % 10
        if k == 9:
            obs.append(Obstacle.aircraft(p, rng.normal(0, 30, 3), 10.0, safety_lat=2.0,
                                         safety_lon=2.0))
        elif k in (3, 6):
            obs.append(Obstacle.column(p, rng.uniform(10, 40), safety=1.2))
        elif k == 5:
            obs.append(Obstacle.ellipsoid(p, 40.0, 15.0, safety_lat=1.3, safety_lon=1.3,
                                          pct_lat=0.0))
        else:
            obs.append(Obstacle.sphere(p, rng.uniform(10, 30), safety=1.4,
                                       pct_lat=rng.uniform(), pct_gyro=0.1,
                                       ds_fraction=0.75))
    return obs


def make(obs, backend, cls=MovingPointPlanner):
    track = StraightTrack((0.0, 0.0, 100.0), 0.0, 0.0, math.radians(45), 0.01 / FT,
                          math.radians(8), 0.005 / FT)
    extra = {"backend": backend} if cls is MovingPointPlanner else {}
    return cls(obs, track, v_od=V_OD, phi_max=math.radians(60), gamma_rmax=math.radians(8),
               dt=0.1, horizon=20, **extra)


def time_plan(pl, reps: int) -> tuple[float, object]:
    start = np.array([330.0, 0.0, 100.0])  # 70 m before the near obstacle: avoidance active
    v0 = np.array([V_OD, 0.0, 0.0])
    plan = pl.plan(start, v0)  # warm-up
    best = math.inf
    for _ in range(3):  # best of three batches (robust to other load)
        t = time.perf_counter()
        for _ in range(reps):
            pl.reset()
            pl.plan(start, v0)
        best = min(best, (time.perf_counter() - t) / reps)
    return best * 1e3, plan


def aircraft_at(t: float, n: int) -> list[Obstacle]:
    """``n`` other aircraft as the closed loop predicts them at time ``t`` (s): converging
    on the moving point's track, sigma sized from the closure speed (m, m/s)."""
    out = []
    for k in range(n):
        ang = math.pi + 0.5 * k  # head-on, then crossing from the side
        v = V_OD * np.array([math.cos(ang), math.sin(ang), 0.0])
        p = np.array([900.0, 20.0 * k, 100.0 + 5.0 * k]) + v * t
        out.append(Obstacle.aircraft(p, v, 5.0, safety_lat=60.0, safety_lon=60.0,
                                     pct_lat=0.5, name=f"other-{k}"))
    return out


def time_moving(n_static: int, n_moving: int, rows: bool, plans: int):
    """ms per plan (best of three flights of ``plans`` plans) and the last flight's
    planned points, with the aircraft given as moving rows or packed with the rest."""
    static = [o for o in scene(n_static) if o.kind != "aircraft"] if n_static else []
    best = math.inf
    for _ in range(3):
        pl = make(static, "vectorized")
        p, v = np.array([0.0, 0.0, 100.0]), np.array([V_OD, 0.0, 0.0])
        points = []
        start = time.perf_counter()
        for k in range(plans):
            t = 0.1 * k
            others = aircraft_at(t, n_moving)
            if rows:
                pl.set_moving(others)
            else:
                pl.set_obstacles(static + others)
            plan = pl.plan(p, v, t0=t, commit=1)
            p, v = plan.positions[0], plan.velocities[0]
            points.append(plan.positions)
        best = min(best, (time.perf_counter() - start) / plans)
    return best * 1e3, np.array(points)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--repeat", type=int, default=200, help="horizons per timing batch")
    args = ap.parse_args()
    vec, loop, diff, cost = {}, {}, {}, {}
    for n in COUNTS:
        obs = scene(n)
        ms, plan_v = time_plan(make(obs, "vectorized"), args.repeat)
        ms_loop, plan_l = time_plan(make(obs, "loop"), max(1, min(args.repeat, 2000 // n)))
        vec[str(n)], loop[str(n)] = round(ms, 4), round(ms_loop, 3)
        diff[str(n)] = float(np.abs(plan_v.positions - plan_l.positions).max())
        cost[str(n)] = float(plan_v.costs.max())
    speedup = {k: round(loop[k] / vec[k], 1) for k in vec}
    mov, packed, mdiff = {}, {}, {}
    for n_static, n_moving in MOVING:
        key = f"{n_static}+{n_moving}"
        plans = max(20, args.repeat)
        ms_rows, pts_rows = time_moving(n_static, n_moving, True, plans)
        ms_packed, pts_packed = time_moving(n_static, n_moving, False, plans)
        mov[key], packed[key] = round(ms_rows, 4), round(ms_packed, 4)
        mdiff[key] = float(np.abs(pts_rows - pts_packed).max())
    mspeed = {k: round(packed[k] / mov[k], 1) for k in mov}
    base = {name: {} for name in BASELINES}
    for n in BASELINE_COUNTS:
        for name, cls in BASELINES.items():
            ms, _ = time_plan(make(scene(n), None, cls), max(5, args.repeat // 10))
            base[name][str(n)] = round(ms, 4)
    ratio = {name: {k: round(v / vec[k], 1) for k, v in d.items()} for name, d in base.items()}
    growth = vec["1000"] / vec["100"]
    out = {
        "benchmark": "planner",
        "horizon": 20,
        "ms_per_horizon": vec,
        "loop_ms_per_horizon": loop,
        "speedup": speedup,
        "max_position_difference_m": diff,
        "max_cost_in_horizon": cost,
        "moving_ms_per_plan": mov,
        "moving_packed_ms_per_plan": packed,
        "moving_speedup": mspeed,
        "moving_max_position_difference_m": mdiff,
        "baseline_ms_per_horizon": base,
        "baseline_ratio": ratio,
        "targets": {
            "under_1ms_at_100": vec["100"] < 1.0,
            "speedup_at_100_at_least_10": speedup["100"] >= 10.0,
            "growth_1000_over_100_at_most_10": growth <= 10.0,
            "same_points_as_loop": max(diff.values()) < 1e-6,
            "moving_under_0.2ms_at_0+1": mov["0+1"] < 0.2,
            "moving_same_points_as_packed": max(mdiff.values()) < 1e-6,
        },
        "python": platform.python_version(),
        "numpy": np.__version__,
    }
    if args.json:
        print(json.dumps(out))
        return
    print("obstacles  vectorised ms  loop ms  speedup  max |dp| m")
    for n in COUNTS:
        k = str(n)
        print(f"{n:9d}  {vec[k]:13.3f}  {loop[k]:7.2f}  {speedup[k]:7.1f}  {diff[k]:.1e}")
    print("static+aircraft  moving rows ms/plan  packed each plan ms/plan  ratio  max |dp| m")
    for k in mov:
        print(f"{k:>15s}  {mov[k]:19.3f}  {packed[k]:24.3f}  {mspeed[k]:5.1f}  "
              f"{mdiff[k]:.1e}")
    print("baseline  obstacles  ms/horizon  x morphing")
    for name, d in base.items():
        for k, v in d.items():
            print(f"{name:>8s}  {k:>9s}  {v:10.3f}  {ratio[name][k]:10.1f}")
    print("targets:", out["targets"])


if __name__ == "__main__":
    main()
