"""What the baseline planners share: a direction chosen point by point, flown within the limits.

The classic potential field (:mod:`~morphnav.navigation.apf`) and the velocity obstacle
(:mod:`~morphnav.navigation.velocity_obstacle`) are reactive: at each step of the horizon
they choose a desired direction at the moving point (from the trajectory vector (27)-(29) of
the active track and the obstacles at their predicted positions at the step's time), and the
point then turns towards it within the aircraft's heading and flight-path limits ((30),
(31), ``|gamma| <= gamma_rmax``) and advances at ``v_od``, exactly as the morphing
planner's points do. :class:`ReactivePlanner` is that loop behind the interface of
:class:`~morphnav.navigation.planner.MovingPointPlanner`; a subclass gives the choice
(:meth:`ReactivePlanner.steer`).

Units: m, m/s, rad, s; frame (N, E, H).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .combined import as_obstacle_set
from .obstacles import Obstacle, ObstacleSet
from .planner import Plan, TrackLike, _set_flight, _wrap
from .trajectory import StraightTrack, TurningTrack

__all__ = ["ReactivePlanner"]


class ReactivePlanner:
    """Moving points steered point by point (module docstring); subclasses give
    :meth:`steer`.

    The constructor and :meth:`plan` take what
    :class:`~morphnav.navigation.planner.MovingPointPlanner` takes (m, m/s, rad, s);
    the morphing-specific settings are accepted and unused.

    Raises
    ------
    ValueError
        With the parameter's name and rule, on an invalid parameter.
    """

    def __init__(self, obstacles: ObstacleSet | Sequence[Obstacle], trajectory: TrackLike, *,
                 v_od: float, phi_max: float, gamma_rmax: float, dt: float,
                 horizon: int = 20, **_unused):
        _set_flight(self, trajectory, v_od, phi_max, gamma_rmax, dt, horizon)
        self.set_obstacles(obstacles)

    def set_obstacles(self, obstacles: ObstacleSet | Sequence[Obstacle]) -> None:
        """Replace the fixed obstacles (and drop the moving ones)."""
        self._fixed = self.obstacles = as_obstacle_set(obstacles)

    def set_moving(self, obstacles: Sequence[Obstacle]) -> None:
        """Replace the moving obstacles (other aircraft, positions m, velocities m/s),
        keeping the fixed ones: the choice sees ``fixed + moving``."""
        moving = tuple(obstacles)
        self.obstacles = (ObstacleSet(self._fixed.obstacles + moving) if moving
                          else self._fixed)

    def reset(self) -> None:
        """Nothing to forget (the choice has no memory beyond the point's direction)."""

    def track_at(self, position):
        """The track active at ``position`` (3,), m."""
        if isinstance(self.trajectory, (StraightTrack, TurningTrack)):
            return self.trajectory
        return self.trajectory(np.asarray(position, dtype=float))

    def steer(self, p: np.ndarray, t: float, xi: float, gamma: float,
              track: tuple[float, float, float]) -> tuple[float, float, float, float, bool]:
        """The desired direction at one moving point.

        Parameters
        ----------
        p : ndarray, shape (3,)
            The point (N, E, H), m.
        t : float
            The step's time, s (obstacles are taken at their positions then).
        xi, gamma : float
            The point's current heading and flight-path angle, rad.
        track : tuple of float
            The unit trajectory vector (N, E, H) of the active track at ``p``.

        Returns
        -------
        xi_des, gamma_des : float
            Desired heading and flight-path angle, rad.
        cost, weight : float
            What the plan reports for the step (``Plan.costs``, ``Plan.weights``).
        stuck : bool
            True where the method has no proper answer (``Plan.stuck``); the point still
            turns towards ``xi_des``, ``gamma_des`` (a method that holds the direction
            returns ``xi``, ``gamma``).
        """
        raise NotImplementedError

    def plan(self, position, velocity, t0: float = 0.0, n: int | None = None,
             commit: int = 1) -> Plan:
        """Plan ``n`` moving points from ``position`` (m) flying ``velocity`` (m/s) at
        ``t0`` (s); see :meth:`MovingPointPlanner.plan` (``commit`` is accepted for the
        interface: nothing is remembered between plans)."""
        n = self.horizon if n is None else int(n)
        if n < 1:
            raise ValueError(f"n: must be a positive integer, got {n!r}")
        p = np.asarray(position, dtype=float).reshape(-1).copy()
        v = np.asarray(velocity, dtype=float).reshape(-1)
        if p.shape != (3,) or v.shape != (3,) or not (np.all(np.isfinite(p))
                                                      and np.all(np.isfinite(v))):
            raise ValueError(f"position, velocity: must be finite (N, E, H) 3-vectors, got "
                             f"{position!r}, {velocity!r}")
        vh = math.hypot(v[0], v[1])
        xi = math.atan2(v[1], v[0]) if vh > 0.0 else self.track_at(p).heading
        ga = math.atan2(v[2], vh)
        rows, stuck = [], []
        for j in range(n):
            t = t0 + j * self.dt
            track = self.track_at(p).direction_scalar(float(p[0]), float(p[1]), float(p[2]))
            xi_des, ga_des, cost, weight, held = self.steer(p, t, xi, ga, track)
            dxi = max(-self.dxi_max, min(self.dxi_max, _wrap(xi_des - xi)))
            xi = _wrap(xi + dxi)
            ga = max(ga - self.dgamma_max, min(ga + self.dgamma_max, ga_des))
            ga = max(-self.gamma_rmax, min(self.gamma_rmax, ga))
            cg = math.cos(ga)
            vel = self.v_od * np.array([cg * math.cos(xi), cg * math.sin(xi), math.sin(ga)])
            p = p + vel * self.dt
            rows.append((*p, *vel, xi, ga, cost, weight))
            stuck.append(held)
        out = np.array(rows)
        return Plan(t0 + self.dt * np.arange(1, n + 1), out[:, 0:3], out[:, 3:6], out[:, 6],
                    out[:, 7], out[:, 8], out[:, 9], np.array(stuck, dtype=bool))
