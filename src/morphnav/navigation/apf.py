"""A classic artificial potential field planner: the baseline the morphing field is judged by.

Khatib's repulsive potential (O. Khatib, "Real-Time Obstacle Avoidance for Manipulators and
Mobile Robots", Int. J. Robotics Research 5(1), 1986): for an obstacle at distance
``rho`` from the point (to its surface) and an influence distance ``rho0``,

    U = 1/2 eta (1/rho - 1/rho0)^2   for rho <= rho0,   0 beyond,
    F = -grad U = eta (1/rho - 1/rho0) / rho^2 * grad rho,

a force along the outward normal that grows without bound at the surface. This is the
repulsive-gradient method of the paper's reference [22], which the morphing potential field
was shown to beat: it has no notion of relative velocity (no morphing ahead of a moving
obstacle), no layering and no circulation; it stalls in local minima where attraction and
repulsion cancel.

Planner (a :class:`~morphnav.navigation.reactive.ReactivePlanner`): at each step the
desired direction is ``normalise(traj + F_total / f_ref)``, ``traj`` the unit trajectory
vector (27)-(29) of the active track and ``F_total`` the sum of the obstacles' forces at
their predicted positions at the step's time; heading and flight-path changes are limited
exactly as the morphing planner's and the point advances at ``v_od``. Choices (ours,
documented): ``rho0`` is the obstacle's lateral avoidance radius ``sigma_lat`` (the same
influence size every planner is given), ``eta`` is set per obstacle so that
``|F| = f_ref = 1`` (repulsion equal to the unit attraction) at ``rho = rho0 / 2``;
``rho`` is measured in the obstacle's scaled metric (a spheroid of semi-axes
``radius_lat``, ``radius_lon``: ``rho = radius_lat (|S (p - c)| - 1)`` with
``S = diag(1/radius_lat, 1/radius_lat, 1/radius_lon)``; a column: horizontal distance to
its axis minus its radius, above its roof none; a ridge: distance to its axis minus its
radius), floored at ``rho_min = 0.01 rho0`` inside.

Units: m, m/s, rad, s; frame (N, E, H).
"""

from __future__ import annotations

import math

import numpy as np

from .combined import as_obstacle_set
from .obstacles import ObstacleSet
from .reactive import ReactivePlanner

__all__ = ["ApfPlanner", "repulsive_potential", "repulsive_force", "influence"]

_RHO_MIN = 0.01  # floor of rho as a fraction of rho0


def influence(oset: ObstacleSet) -> tuple[np.ndarray, np.ndarray]:
    """``rho0`` (m) and ``eta`` (m^3, so that ``|F| = 1`` at ``rho0 / 2``) per obstacle."""
    rho0 = np.where(oset.kind == "ridge", oset.sigma[1], oset.sigma[0])
    # |F|(rho0/2) = eta (2/rho0 - 1/rho0) (2/rho0)^2 = 4 eta / rho0^3 = 1
    return rho0, rho0 ** 3 / 4.0


def _distance(oset: ObstacleSet, p, t: float):
    """``rho`` (n,) m and its gradient (3, n) at one point ``p`` (3,) and time ``t`` (s)."""
    pos, _ = oset.states_at([t])
    c = pos[0]
    d = np.asarray(p, dtype=float)[:, None] - c
    n = oset.n
    rho = np.full(n, math.inf)
    grad = np.zeros((3, n))
    rl, rv = oset.radius
    kind = oset.kind
    ell = (kind == "ellipsoid") | (kind == "aircraft")
    if ell.any():
        s = np.vstack([1.0 / rl[ell], 1.0 / rl[ell], 1.0 / rv[ell]])
        q = d[:, ell] * s
        nq = np.sqrt(np.sum(q * q, axis=0))
        rho[ell] = rl[ell] * (nq - 1.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            grad[:, ell] = np.where(nq > 0, rl[ell] * q * s / nq, 0.0)
    col = kind == "column"
    if col.any():
        h = np.hypot(d[0, col], d[1, col])
        below = p[2] < oset.roof[col]
        rho[col] = np.where(below, h - rl[col], math.inf)
        with np.errstate(invalid="ignore", divide="ignore"):
            g = np.where(h > 0, 1.0 / h, 0.0) * below
        grad[0, col] = d[0, col] * g
        grad[1, col] = d[1, col] * g
    rid = kind == "ridge"
    if rid.any():
        ax = oset.axis[:, rid]
        along = d[0, rid] * ax[0] + d[1, rid] * ax[1]
        perp = np.vstack([d[0, rid] - along * ax[0], d[1, rid] - along * ax[1], d[2, rid]])
        r = np.sqrt(np.sum(perp * perp, axis=0))
        rho[rid] = r - rv[rid]
        with np.errstate(invalid="ignore", divide="ignore"):
            grad[:, rid] = np.where(r > 0, perp / r, 0.0)
    return rho, grad


def repulsive_potential(obstacles, p, t: float = 0.0) -> np.ndarray:
    """Khatib's ``U`` of each obstacle at point ``p`` (3,) m and time ``t`` (s); (n,), m."""
    oset = as_obstacle_set(obstacles)
    rho0, eta = influence(oset)
    rho, _ = _distance(oset, p, t)
    rho = np.maximum(rho, _RHO_MIN * rho0)
    return np.where(rho <= rho0, 0.5 * eta * (1.0 / rho - 1.0 / rho0) ** 2, 0.0)


def repulsive_force(obstacles, p, t: float = 0.0) -> np.ndarray:
    """``F = -grad U`` of each obstacle at ``p`` (3,) m and time ``t`` (s); (3, n),
    dimensionless (the unit attraction's scale)."""
    oset = as_obstacle_set(obstacles)
    rho0, eta = influence(oset)
    rho, grad = _distance(oset, p, t)
    rho = np.maximum(rho, _RHO_MIN * rho0)  # inside: the surface's force, outwards
    mag = np.where(rho <= rho0, eta * (1.0 / rho - 1.0 / rho0) / (rho * rho), 0.0)
    return mag * grad


class ApfPlanner(ReactivePlanner):
    """Moving points from a classic repulsive potential field (module docstring).

    The constructor and :meth:`plan` take what
    :class:`~morphnav.navigation.planner.MovingPointPlanner` takes (m, m/s, rad, s);
    ``gamma_max`` and the morphing-specific settings are accepted and unused. In a plan,
    ``costs`` holds ``min(1, |F_total|)``, ``weights`` the share ``|F| / (1 + |F|)`` of
    the repulsion and ``stuck`` marks steps where attraction and repulsion cancel
    (``|sum| < 0.05``: a local minimum; the point then holds its direction).

    Raises
    ------
    ValueError
        With the parameter's name and rule, on an invalid parameter.
    """

    def steer(self, p, t, xi, gamma, track):
        """``normalise(traj + F_total)`` at ``p`` (m) and ``t`` (s); see
        :meth:`ReactivePlanner.steer`."""
        oset = self.obstacles
        F = repulsive_force(oset, p, t).sum(axis=1) if oset.n else np.zeros(3)
        f = float(np.linalg.norm(F))
        dN, dE, dH = track[0] + F[0], track[1] + F[1], track[2] + F[2]
        mag = math.sqrt(dN * dN + dE * dE + dH * dH)
        if mag < 0.05:
            return xi, gamma, min(1.0, f), f / (1.0 + f), True
        return (math.atan2(dE, dN), math.atan2(dH, math.hypot(dN, dE)), min(1.0, f),
                f / (1.0 + f), False)
