"""A velocity-obstacle planner: the second baseline the morphing field is judged by.

The velocity obstacle (P. Fiorini and Z. Shiller, "Motion Planning in Dynamic Environments
Using Velocity Obstacles", Int. J. Robotics Research 17(7), 1998) of an obstacle is the set
of the point's velocities that bring it inside the obstacle's protected zone within a
look-ahead time ``T``, the obstacle flying on at its own velocity. It is a cone in velocity
space, of half-angle ``asin(R / D)`` about the line of sight for a sphere of radius ``R``
at distance ``D`` (a static one, ``T`` long enough). Where the field methods push, the
velocity obstacle chooses: among the velocities it may fly, the one nearest the one it
wants that stays out of every cone.

Planner (a :class:`~morphnav.navigation.reactive.ReactivePlanner`): at each step of the
horizon, the candidates are the velocities of speed ``v_od`` at headings every
``heading_step`` around the desired one (the trajectory vector (27)-(29) of the active
track) and at ``n_flight_paths`` flight-path angles across ``[-gamma_rmax, gamma_rmax]``
(and the desired one). For each candidate and obstacle (at its predicted position at the
step's time, moving at its velocity then) the relative straight line gives the time of
entry into the protected zone, in closed form. The chosen candidate is

1. the desired direction if it enters no zone within ``T``; else, of those that enter
   none, the one minimising the angle to the desired direction plus twice the angle to
   the point's current direction: a point already flying free holds its direction until
   the desired one is free again, so the side taken is kept (the track's pull back
   towards the obstacle would otherwise switch it, measured);
2. else, outside every zone: the one entering latest;
3. else (inside a zone): the one leaving the zones it is inside soonest.

The point then turns towards it within the heading and flight-path limits, as every
planner's points do. Step 2 or 3 is reported as ``stuck`` (no conflict-free velocity;
the point still steers by the rule).

Protected zones (ours, documented): the obstacle's avoidance size, the same information
the other planners are given (``sigma_lat`` and ``sigma_lon``, m): a spheroid of
semi-axes ``sigma_lat, sigma_lat, sigma_lon`` about an ellipsoid's (or another aircraft's)
centre; a vertical cylinder of radius ``sigma_lat`` about a column's axis, up to its roof;
a horizontal cylinder of radius ``sigma_lon`` about a ridge's axis.

Units: m, m/s, rad, s; frame (N, E, H).
"""

from __future__ import annotations

import math

import numpy as np

from .obstacles import ObstacleSet
from .reactive import ReactivePlanner

__all__ = ["VelocityObstaclePlanner", "entry_times", "DEFAULT_LOOKAHEAD"]

#: Weight of the turn from the current direction against the deviation from the desired
#: one: above 1, a point flying a free direction holds it until the desired one is free
#: (by the triangle inequality no other free candidate scores lower), so the side taken
#: is kept.
_HOLD = 2.0

#: Look-ahead ``T`` (s) by default: a 180 deg turn at a 45 deg bank at 100 kt takes about
#: 17 s, and a conflict seen later than that may leave no way out.
DEFAULT_LOOKAHEAD = 20.0


def entry_times(oset: ObstacleSet, p, t: float, velocities) -> tuple[np.ndarray, np.ndarray]:
    """When the straight lines from ``p`` enter and leave each obstacle's protected zone.

    Parameters
    ----------
    oset : ObstacleSet
        The obstacles, taken at their positions at ``t`` and flying on at their
        velocities then.
    p : array_like, shape (3,)
        The point (N, E, H), m.
    t : float
        Time, s.
    velocities : array_like, shape (K, 3)
        Candidate velocities of the point (N, E, H), m/s.

    Returns
    -------
    enter, leave : ndarray, shape (K, n)
        Seconds from ``t`` to the entry into and the exit from each zone along each
        candidate's line (``enter = 0`` when inside now; both ``inf`` when the line never
        enters, or entered only in the past).
    """
    pos, vel = oset.states_at([t])
    d = np.asarray(p, dtype=float)[:, None] - pos[0]                      # (3, n)
    r = np.asarray(velocities, dtype=float)[:, :, None] - vel[0][None]    # (K, 3, n)
    K, n = r.shape[0], oset.n
    sl, sv = oset.sigma
    kind = oset.kind
    # the zone as a quadratic |A (d + r tau)|^2 < 1 with A per kind (column: horizontal
    # only, ridge: perpendicular to its axis)
    qd = np.zeros((3, n))
    qr = np.zeros((K, 3, n))
    ell = (kind == "ellipsoid") | (kind == "aircraft")
    s = np.vstack([1.0 / sl, 1.0 / sl, 1.0 / sv])
    qd[:, ell] = d[:, ell] * s[:, ell]
    qr[:, :, ell] = r[:, :, ell] * s[None, :, ell]
    col = kind == "column"
    qd[:2, col] = d[:2, col] / sl[col]
    qr[:, :2, col] = r[:, :2, col] / sl[col]
    rid = kind == "ridge"
    if rid.any():
        ax = oset.axis[:, rid]
        along_d = d[0, rid] * ax[0] + d[1, rid] * ax[1]
        along_r = r[:, 0, rid] * ax[0] + r[:, 1, rid] * ax[1]
        qd[0, rid] = (d[0, rid] - along_d * ax[0]) / sv[rid]
        qd[1, rid] = (d[1, rid] - along_d * ax[1]) / sv[rid]
        qd[2, rid] = d[2, rid] / sv[rid]
        qr[:, 0, rid] = (r[:, 0, rid] - along_r * ax[0]) / sv[rid]
        qr[:, 1, rid] = (r[:, 1, rid] - along_r * ax[1]) / sv[rid]
        qr[:, 2, rid] = r[:, 2, rid] / sv[rid]
    a = np.sum(qr * qr, axis=1)                                            # (K, n)
    b = 2.0 * np.sum(qr * qd[None], axis=1)
    c = np.broadcast_to(np.sum(qd * qd, axis=0) - 1.0, (K, n))
    disc = b * b - 4.0 * a * c
    # no relative motion in the zone's metric (rounding of an along-axis motion included)
    moving = a > 1e-16 * np.sum(r * r, axis=1) * (1.0 / sl ** 2 + 1.0 / sv ** 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.sqrt(np.maximum(disc, 0.0))
        t1 = np.where(moving, (-b - root) / (2.0 * a), np.where(c < 0, -math.inf, math.inf))
        t2 = np.where(moving, (-b + root) / (2.0 * a), np.where(c < 0, math.inf, -math.inf))
    miss = moving & (disc <= 0)
    t1 = np.where(miss, math.inf, t1)
    t2 = np.where(miss, -math.inf, t2)
    if oset.has_roof:  # a column's zone ends at its roof: h0 + vz tau < roof
        h0 = float(np.asarray(p, dtype=float)[2])
        vz = np.asarray(velocities, dtype=float)[:, 2][:, None]            # (K, 1)
        gap = oset.roof[None] - h0                                          # (1, n)
        with np.errstate(divide="ignore", invalid="ignore"):
            tr = gap / vz
        lo = np.where(vz < 0, np.maximum(t1, tr), t1)
        hi = np.where(vz > 0, np.minimum(t2, tr), t2)
        never = (vz == 0) & (gap <= 0)
        fin = np.isfinite(oset.roof)[None]
        t1 = np.where(fin, np.where(never, math.inf, lo), t1)
        t2 = np.where(fin, np.where(never, -math.inf, hi), t2)
    empty = (t2 < 0) | (t2 <= t1)
    enter = np.where(empty, math.inf, np.maximum(t1, 0.0))
    leave = np.where(empty, math.inf, t2)
    return enter, leave


class VelocityObstaclePlanner(ReactivePlanner):
    """Moving points steered out of the obstacles' velocity obstacles (module docstring).

    Parameters
    ----------
    obstacles, trajectory, v_od, phi_max, gamma_rmax, dt, horizon
        As :class:`~morphnav.navigation.planner.MovingPointPlanner` (m, m/s, rad, s).
    lookahead : float
        Look-ahead ``T`` of the velocity obstacles, s (> 0).
    heading_step : float
        Spacing of the candidate headings, rad (in ``(0, pi/4]``).
    n_flight_paths : int
        Candidate flight-path angles evenly across ``[-gamma_rmax, gamma_rmax]`` (>= 1;
        one: level only), besides the desired one.
    **_unused
        The morphing-specific settings, accepted and unused.

    Notes
    -----
    In a plan, ``costs`` holds the share of the candidates that enter a zone within ``T``
    (0: nothing near, 1: every velocity in conflict), ``weights`` the angle between the
    chosen and the desired direction over ``pi``, and ``stuck`` the steps where no
    candidate is free of conflict.

    Raises
    ------
    ValueError
        With the parameter's name and rule, on an invalid parameter.
    """

    def __init__(self, obstacles, trajectory, *, v_od: float, phi_max: float,
                 gamma_rmax: float, dt: float, horizon: int = 20,
                 lookahead: float = DEFAULT_LOOKAHEAD, heading_step: float = math.radians(5.0),
                 n_flight_paths: int = 5, **_unused):
        super().__init__(obstacles, trajectory, v_od=v_od, phi_max=phi_max,
                         gamma_rmax=gamma_rmax, dt=dt, horizon=horizon)
        lookahead, heading_step = float(lookahead), float(heading_step)
        if not (math.isfinite(lookahead) and lookahead > 0):
            raise ValueError(f"lookahead: must be a positive time (s), got {lookahead!r}")
        if not (0 < heading_step <= math.pi / 4):
            raise ValueError(f"heading_step: must be in (0, pi/4] rad, got {heading_step!r}")
        if int(n_flight_paths) != n_flight_paths or n_flight_paths < 1:
            raise ValueError(f"n_flight_paths: must be a positive integer, got "
                             f"{n_flight_paths!r}")
        self.lookahead, self.heading_step = lookahead, heading_step
        m = math.ceil(math.pi / heading_step)
        #: Heading offsets from the desired heading, rad, and flight-path angles, rad.
        self._offsets = heading_step * np.arange(-m, m + 1)
        self._gammas = (np.zeros(1) if n_flight_paths == 1
                        else np.linspace(-self.gamma_rmax, self.gamma_rmax, int(n_flight_paths)))
        #: Index of the desired direction among the candidates (heading offset 0, the
        #: desired flight path first).
        self._desired = m * (self._gammas.size + 1)

    def candidates(self, xi_des: float, gamma_des: float) -> tuple[np.ndarray, np.ndarray]:
        """The candidate headings and flight-path angles (rad), ``(K,)`` each, around the
        desired heading ``xi_des`` and with the desired ``gamma_des`` (rad, clipped);
        candidate ``self._desired`` is the desired direction."""
        ga = np.append(np.clip(gamma_des, -self.gamma_rmax, self.gamma_rmax), self._gammas)
        xi = xi_des + self._offsets
        return np.repeat(xi, ga.size), np.tile(ga, xi.size)

    def steer(self, p, t, xi, gamma, track):
        """The chosen candidate at ``p`` (m) and ``t`` (s); see
        :meth:`ReactivePlanner.steer`."""
        tN, tE, tH = track
        xi_des = math.atan2(tE, tN)
        ga_des = math.atan2(tH, math.hypot(tN, tE))
        oset = self.obstacles
        if not oset.n:
            return xi_des, ga_des, 0.0, 0.0, False
        cx, cg = self.candidates(xi_des, ga_des)
        units = np.column_stack([np.cos(cg) * np.cos(cx), np.cos(cg) * np.sin(cx), np.sin(cg)])
        enter, leave = entry_times(oset, p, t, self.v_od * units)
        first = enter.min(axis=1)
        free = first > self.lookahead
        want = np.array([math.cos(ga_des) * math.cos(xi_des),
                         math.cos(ga_des) * math.sin(xi_des), math.sin(ga_des)])
        now = np.array([math.cos(gamma) * math.cos(xi), math.cos(gamma) * math.sin(xi),
                        math.sin(gamma)])
        dev = np.arccos(np.clip(units @ want, -1.0, 1.0))
        turn = np.arccos(np.clip(units @ now, -1.0, 1.0))
        score = dev + _HOLD * turn
        if free[self._desired]:
            k = self._desired
        elif free.any():
            k = int(np.argmin(np.where(free, score, math.inf)))
        elif (first > 0).any():  # every line enters a zone: the one entering latest
            late = np.where(first > 0, first, -math.inf)
            k = int(np.argmax(late - 1e-6 * score))
        else:  # inside: leave the zones one is in soonest
            out = np.where(enter <= 0, leave, 0.0).max(axis=1)
            k = int(np.argmin(out + 1e-6 * score))
        cost = 1.0 - float(free.mean())
        return float(cx[k]), float(cg[k]), cost, float(dev[k]) / math.pi, not free.any()
