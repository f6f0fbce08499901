"""Coordinated resolution without communication: both aircraft pick compatible senses.

Two aircraft that avoid each other with their own morphing fields each choose a side from
what *their* planner sees: the other aircraft relative to their own moving point, which
leads or trails the aircraft. Near a symmetric geometry the two views can disagree and the
manoeuvres cancel (both turn towards the same side of the world, both climb). The rule
here gives both the same answer from the same data, with no message exchanged:

* **Geometry.** From the two aircraft's positions and ground velocities (what each sees of
  the other: ADS-B or a track), the relative position ``r = p_other - p_own`` and velocity
  ``v = v_other - v_own``, the time of horizontal closest approach
  ``t = max(0, -r_h . v_h / |v_h|^2)`` and the predicted miss there: horizontal
  ``m_h = r_h + v_h t``, vertical ``m_v = r_H + v_H t``. For the other aircraft every one
  of these is exactly negated (``t`` is the same), so the senses below are opposite in
  the world: compatible by construction.
* **Horizontal sense.** Keep the other on the side it is predicted to pass (own aircraft
  moves away from ``m_h``: the miss grows for both). A tie (``|m_h| < tie_distance``,
  a symmetric head-on or a same-line overtake) is broken by the rules of the air: each
  passes on the right of its relative velocity ``v_own - v_other``, which for the pair is
  again opposite in the world.
* **Vertical sense.** Keep the other on the side it is predicted at CPA (``m_v > 0``: the
  other above, own aircraft descends). A tie (``|m_v| < tie_distance``) is broken by the
  aircraft's identities (names, as the ICAO 24-bit address breaks TCAS II ties): the lower
  one climbs, the other descends. (The morphing field's own longitudinal tie, "a head-on
  obstacle is climbed over", would make *both* climb.)
* **Applied to the field** by :func:`oriented_obstacle`: the other aircraft's position as
  the planner sees it is reflected, when it lies on the other side, about the line
  through the moving point along the relative velocity (horizontally, then vertically),
  so that the morphing field, its gyroscopic term and the stuck rule all pass it on the
  chosen side. The relative motion is parallel to that line, so the reflected track keeps
  its distance from it over the horizon; the lateral cost is unchanged (the reflection
  keeps ``|d|`` and ``d . u``). Aircraft whose horizontal range is not decreasing
  (``r_h . v_h >= 0``) are left as they are.

Aircraft that do not coordinate (non-cooperative intruders, or equipped but uncoordinated
ones) keep the plain field. Units: m, m/s, s; frame (N, E, H).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = ["Senses", "resolution_senses", "oriented_obstacle", "TIE_DISTANCE"]

#: Predicted miss distance (m) below which a sense is a tie and the tie rules decide.
TIE_DISTANCE = 1.0


class Senses(NamedTuple):
    """The senses one aircraft resolves a conflict with.

    Attributes
    ----------
    keep_h : ndarray, shape (2,)
        Unit horizontal vector (N, E): the side of the own aircraft the other is kept on.
    keep_v : int
        +1: the other is kept above (own aircraft goes below it), -1: kept below.
    t_cpa : float
        Time to horizontal closest approach, s (0 when diverging).
    miss_h, miss_v : float
        Predicted horizontal distance (m, >= 0) and vertical miss (m, other above
        positive) at that time.
    diverging : bool
        True when the horizontal range is not decreasing (nothing to resolve).
    """

    keep_h: np.ndarray
    keep_v: int
    t_cpa: float
    miss_h: float
    miss_v: float
    diverging: bool


def _floats3(x) -> list[float]:
    """A 3-vector (m or m/s) as three Python floats."""
    return np.asarray(x, dtype=float).reshape(3).tolist()


def resolution_senses(p_own, v_own, p_other, v_other, own_id: str, other_id: str,
                      tie_distance: float = TIE_DISTANCE) -> Senses:
    """The coordinated senses of the own aircraft against another (module docstring).

    Parameters
    ----------
    p_own, v_own, p_other, v_other : array_like, shape (3,)
        Positions (N, E, H), m, and ground velocities, m/s, of the two aircraft.
    own_id, other_id : str
        Identities (compared only to break a vertical tie; must differ).
    tie_distance : float
        m.

    Returns
    -------
    Senses

    Raises
    ------
    ValueError
        When the identities are equal (the vertical tie could not be broken).
    """
    if own_id == other_id:
        raise ValueError(f"own_id, other_id: must differ to break ties, both {own_id!r}")
    # on floats (called at every plan: NumPy on 3-vectors costs more than the arithmetic)
    po, pw = _floats3(p_other), _floats3(p_own)
    vo, vw = _floats3(v_other), _floats3(v_own)
    r = (po[0] - pw[0], po[1] - pw[1], po[2] - pw[2])
    v = (vo[0] - vw[0], vo[1] - vw[1], vo[2] - vw[2])
    vh2 = v[0] * v[0] + v[1] * v[1]
    closing = r[0] * v[0] + r[1] * v[1]
    t = max(0.0, -closing / vh2) if vh2 > 0.0 else 0.0
    mN, mE = r[0] + v[0] * t, r[1] + v[1] * t
    mv = r[2] + v[2] * t
    mh = math.hypot(mN, mE)
    if mh >= tie_distance:
        keep = np.array([mN / mh, mE / mh])
    else:
        # the other kept on the left of w = v_own - v_other: each passes right of w
        wN, wE = -v[0], -v[1]
        wn = math.hypot(wN, wE)
        if wn == 0.0:  # no relative motion: keep it where it is (or East, if coincident)
            rn = math.hypot(r[0], r[1])
            keep = np.array([r[0] / rn, r[1] / rn]) if rn > 0 else np.array([0.0, 1.0])
        else:
            keep = np.array([wE / wn, -wN / wn])
    if abs(mv) >= tie_distance:
        kv = 1 if mv > 0.0 else -1
    else:
        kv = -1 if own_id < other_id else 1  # the lower identity climbs
    return Senses(keep, kv, t, mh, mv, closing >= 0.0)


def oriented_obstacle(position, velocity, mp, mp_v, senses: Senses
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The other aircraft's position as the planner should see it to pass it on ``senses``.

    Parameters
    ----------
    position, velocity : array_like, shape (3,)
        The other aircraft's position (N, E, H), m, and velocity, m/s.
    mp, mp_v : array_like, shape (3,)
        The own planner's moving point and its velocity (where the plan starts), m, m/s.
    senses : Senses
        From :func:`resolution_senses`.

    Returns
    -------
    position, velocity : ndarray, shape (3,)
        The (possibly reflected) position and the unchanged velocity.
    """
    V = np.array(velocity, dtype=float)
    if senses.diverging:
        return np.array(position, dtype=float), V
    # on floats (called at every plan: NumPy on 3-vectors costs more than the arithmetic)
    PN, PE, PH = _floats3(position)
    VN, VE, VH = V.tolist()
    mN, mE, mH = _floats3(mp)
    mvN, mvE, mvH = _floats3(mp_v)
    # horizontal: the side of the line through mp along w = v_mp - V (the field's v_r)
    wN, wE = mvN - VN, mvE - VE
    wn = math.hypot(wN, wE)
    if wn > 0.0:
        uN, uE = wN / wn, wE / wn
        dN, dE = PN - mN, PE - mE
        kN, kE = float(senses.keep_h[0]), float(senses.keep_h[1])
        off = uN * dE - uE * dN  # > 0: right of w
        want = uN * kE - uE * kN
        if want != 0.0 and off * want <= 0.0:
            along = dN * uN + dE * uE
            # reflect (|off| kept; a point on the line is put just on the wanted side)
            o = max(abs(off), 1e-3) * math.copysign(1.0, want)
            PN = mN + along * uN - o * uE
            PE = mE + along * uE + o * uN
    # vertical: the side of the line through mp along (w, v_mp,H - V_H) in the plane of
    # the moving point's heading
    vh = math.hypot(mvN, mvE)
    cN, cE = (mvN / vh, mvE / vh) if vh > 0.0 else (1.0, 0.0)
    ua = wN * cN + wE * cE
    uz = mvH - VH
    d_along = (PN - mN) * cN + (PE - mE) * cE
    slope = uz / ua if abs(ua) > 1e-9 * max(1.0, abs(uz)) else 0.0
    delta = (PH - mH) - d_along * slope  # height above the line
    if delta * senses.keep_v <= 0.0:
        PH -= delta - max(abs(delta), 1e-3) * senses.keep_v
    return np.array([PN, PE, PH]), V
