"""Dryden turbulence after MIL-F-8785C (low-altitude scale lengths and intensities).

Spectra and filters
-------------------
With ``V`` the airspeed (m/s), ``L`` a scale length (m) and ``sigma`` an intensity
(m/s), the one-sided power spectral densities in temporal frequency ``omega`` (rad/s),
normalised so that ``integral_0^inf Phi(omega) d omega = sigma**2``, are

    Phi_u(omega) = sigma_u**2 (2 L_u / (pi V)) / (1 + (L_u omega / V)**2)
    Phi_v(omega) = sigma_v**2 (L_v / (pi V)) (1 + 3 (L_v omega / V)**2)
                   / (1 + (L_v omega / V)**2)**2

and ``Phi_w`` like ``Phi_v`` with ``L_w``, ``sigma_w``. They are the outputs of the
forming filters

    H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + (L_u / V) s)
    H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) (L_v / V) s) / (1 + (L_v / V) s)**2

driven by white noise.

White-noise normalisation (our convention)
------------------------------------------
The filters are driven by zero-mean Gaussian white noise ``eta(t)`` of **one-sided PSD
1 per rad/s**, i.e. autocorrelation ``E[eta(t) eta(t + tau)] = pi delta(tau)``
(two-sided intensity ``pi``). With this, the variance of each output is exactly
``sigma**2``; the tests check the variance and the spectrum.

Frozen turbulence and the discretisation
----------------------------------------
The turbulence is a frozen spatial field (Taylor's hypothesis): the filters are run in
the distance ``x`` flown through the air mass, ``dx = V dt``, with the spatial forms
``H(s_x)`` (``L / V`` replaced by ``L``, spatial white noise of intensity ``pi`` per m).
For constant ``V`` this is exactly the temporal filter above; when the airspeed changes
from step to step the statistics per metre flown stay right.

Each filter is a linear SDE ``dz/dx = A z + B eta`` whose exact discretisation over a
step ``ds`` is

    z_{k+1} = Ad z_k + q_k,   Ad = expm(A ds),   q_k ~ N(0, Qd),
    Qd = P - Ad P Ad^T,

with ``P`` the stationary covariance (``A P + P A^T + pi B B^T = 0``). This is the
Van Loan integral ``Qd = int_0^ds e^{A r} B pi B^T e^{A^T r} dr`` in closed form, so the
sampled sequence has exactly the covariance of the continuous process at the sample
instants for any step (no dependence on ``dt`` as with a zero-order hold of noise of
variance ``pi/dt``). The state starts from the stationary distribution (drawn at
:meth:`DrydenTurbulence.reset`), so the process is stationary from t = 0.

Scale lengths and intensities (MIL-F-8785C, h in ft inside the formulas)
--------------------------------------------------------------------------
- ``h < 10 ft`` is clamped to 10 ft (the low-altitude model's lower limit).
- ``h <= 1000 ft``: ``L_w = h``, ``L_u = L_v = h / (0.177 + 0.000823 h)**1.2``;
  ``sigma_w = 0.1 W20``, ``sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)**0.4``.
- ``h >= 2000 ft``: ``L_u = L_v = L_w = 1750 ft``.
- between: each ``L`` blends linearly in ``h`` from its 1000 ft value to 1750 ft.
- intensities above 1000 ft: the formula is held at its 1000 ft value, where
  ``0.177 + 0.000823 * 1000 = 1`` makes it isotropic (``sigma_u = sigma_v = sigma_w =
  0.1 W20``). The medium/high-altitude exceedance-probability charts of the
  specification are not part of this model.
- ``W20`` (wind speed at 20 ft): light 15 kt, moderate 30 kt, severe 45 kt, or any
  value given in m/s.

Axes
----
The components ``(u, v, w)`` are resolved in the turbulence axes: ``u`` horizontal
along the heading ``heading_rad`` (rad, from North towards East), ``v`` horizontal to
its right (heading + 90 deg), ``w`` down. MIL-F-8785C aligns the low-altitude axes with
the mean wind (or the flight path); set ``heading_rad`` to the mean flight direction
(or assign the attribute each step to follow the aircraft's heading). Since
``sigma_u = sigma_v`` and ``L_u = L_v`` at low altitude, the choice changes only the
spectral shape along each horizontal axis, not the intensity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_continuous_lyapunov
from scipy.signal import lfilter

from morphnav.wind.base import FT_M, KT_MPS, WindBase, check_finite

__all__ = [
    "DrydenParameters",
    "DrydenTurbulence",
    "INTENSITY_W20_KT",
    "dryden_parameters",
    "dryden_psd",
]

#: W20 (wind speed at 20 ft), kt, of the MIL-F-8785C low-altitude intensity presets.
INTENSITY_W20_KT: dict[str, float] = {"light": 15.0, "moderate": 30.0, "severe": 45.0}

_H_MIN_FT = 10.0
_H_LOW_FT = 1000.0
_H_HIGH_FT = 2000.0
_L_HIGH_FT = 1750.0


@dataclass(frozen=True)
class DrydenParameters:
    """Dryden scale lengths and intensities at one height.

    Attributes
    ----------
    height_m : float
        Height above ground the values are for, m (before the 10 ft clamp).
    w20_mps : float
        Wind speed at 20 ft, m/s.
    sigma_u, sigma_v, sigma_w : float
        Turbulence intensities (standard deviations), m/s.
    length_u, length_v, length_w : float
        Scale lengths, m.
    """

    height_m: float
    w20_mps: float
    sigma_u: float
    sigma_v: float
    sigma_w: float
    length_u: float
    length_v: float
    length_w: float


def _low_altitude_lengths_ft(h_ft: float) -> tuple[float, float]:
    """(L_u = L_v, L_w), ft, of the low-altitude model at h (ft)."""
    luv = h_ft / (0.177 + 0.000823 * h_ft) ** 1.2
    return luv, h_ft


def dryden_parameters(height_m: float, w20_mps: float) -> DrydenParameters:
    """MIL-F-8785C Dryden scale lengths and intensities (see the module docstring).

    Parameters
    ----------
    height_m : float
        Height above ground, m (>= 0; below 10 ft it is clamped to 10 ft).
    w20_mps : float
        Wind speed at 20 ft, m/s (>= 0).

    Returns
    -------
    DrydenParameters
        Intensities in m/s, scale lengths in m.
    """
    height_m = check_finite("height_m", height_m, nonnegative=True)
    w20_mps = check_finite("w20_mps", w20_mps, nonnegative=True)
    h = max(height_m / FT_M, _H_MIN_FT)
    if h <= _H_LOW_FT:
        luv, lw = _low_altitude_lengths_ft(h)
    elif h >= _H_HIGH_FT:
        luv = lw = _L_HIGH_FT
    else:
        frac = (h - _H_LOW_FT) / (_H_HIGH_FT - _H_LOW_FT)
        luv0, lw0 = _low_altitude_lengths_ft(_H_LOW_FT)
        luv = luv0 + frac * (_L_HIGH_FT - luv0)
        lw = lw0 + frac * (_L_HIGH_FT - lw0)
    hc = min(h, _H_LOW_FT)
    sigma_w = 0.1 * w20_mps
    sigma_uv = sigma_w / (0.177 + 0.000823 * hc) ** 0.4
    return DrydenParameters(
        height_m=height_m,
        w20_mps=w20_mps,
        sigma_u=sigma_uv,
        sigma_v=sigma_uv,
        sigma_w=sigma_w,
        length_u=luv * FT_M,
        length_v=luv * FT_M,
        length_w=lw * FT_M,
    )


def dryden_psd(
    omega: np.ndarray | float, sigma: float, length: float, airspeed: float, longitudinal: bool
) -> np.ndarray:
    """One-sided Dryden PSD in temporal frequency.

    Parameters
    ----------
    omega : float or numpy.ndarray
        Angular frequency, rad/s (>= 0).
    sigma : float
        Intensity, m/s.
    length : float
        Scale length, m.
    airspeed : float
        Airspeed V, m/s (> 0).
    longitudinal : bool
        True for the u form, False for the v/w form.

    Returns
    -------
    numpy.ndarray
        PSD, (m/s)^2 per rad/s; ``integral_0^inf PSD d omega = sigma**2``.
    """
    x = (length * np.asarray(omega, dtype=float) / airspeed) ** 2
    if longitudinal:
        return sigma**2 * (2.0 * length / (math.pi * airspeed)) / (1.0 + x)
    return sigma**2 * (length / (math.pi * airspeed)) * (1.0 + 3.0 * x) / (1.0 + x) ** 2


class _FormingFilter:
    """One Dryden forming filter in the spatial variable (m), exactly discretised.

    First order (u): ``z' = (-z + eta)/L``, ``y = sigma sqrt(2L/pi) z``.
    Second order (v, w): states ``(z2, z1)`` with ``z2 = eta/(1 + L s)``,
    ``z1 = z2/(1 + L s)``; ``y = sigma sqrt(L/pi) (sqrt(3) z2 + (1 - sqrt(3)) z1)``,
    which is ``sigma sqrt(L/pi) (1 + sqrt(3) L s)/(1 + L s)^2 eta``.
    In both cases ``A = (-I + N)/L`` with ``N`` nilpotent, so
    ``expm(A ds) = exp(-ds/L) (I + N ds/L)``.
    """

    def __init__(self, order: int, sigma: float, length: float) -> None:
        self.order = order
        self.length = length
        inv = 1.0 / length
        if order == 1:
            self.N = np.zeros((1, 1))
            B = np.array([[inv]])
            self.C = sigma * math.sqrt(2.0 * length / math.pi) * np.array([1.0])
        else:
            self.N = np.array([[0.0, 0.0], [1.0, 0.0]])
            B = np.array([[inv], [0.0]])
            s3 = math.sqrt(3.0)
            self.C = sigma * math.sqrt(length / math.pi) * np.array([s3, 1.0 - s3])
        self.A = (-np.eye(order) + self.N) * inv
        self.B = B
        P = solve_continuous_lyapunov(self.A, -math.pi * B @ B.T)
        self.P = 0.5 * (P + P.T)
        self.P_sqrt = _psd_sqrt(self.P)
        self._cache_ds: float | None = None
        self._cache: tuple[np.ndarray, np.ndarray] | None = None

    def transition(self, ds: float) -> tuple[np.ndarray, np.ndarray]:
        """(Ad, S) for a step of ds m, with ``S S^T = Qd``."""
        if ds != self._cache_ds:
            r = ds / self.length
            Ad = math.exp(-r) * (np.eye(self.order) + self.N * r)
            Qd = self.P - Ad @ self.P @ Ad.T
            self._cache = (Ad, _psd_sqrt(0.5 * (Qd + Qd.T)))
            self._cache_ds = ds
        assert self._cache is not None
        return self._cache


def _psd_sqrt(M: np.ndarray) -> np.ndarray:
    """A matrix S with S S^T = M for a symmetric positive semi-definite M."""
    lam, vec = np.linalg.eigh(M)
    return vec * np.sqrt(np.clip(lam, 0.0, None))[None, :]


class DrydenTurbulence(WindBase):
    """Dryden turbulence met by one aircraft, MIL-F-8785C low-altitude model.

    See the module docstring for the spectra, the white-noise normalisation (one-sided
    PSD 1 per rad/s, i.e. intensity pi), the exact discretisation and the axes.

    Parameters
    ----------
    height_m : float
        Height above ground for the scale lengths and intensities, m (>= 0; fixed for
        the life of the object).
    w20_mps : float, optional
        Wind speed at 20 ft, m/s (>= 0). Overrides ``intensity`` when given.
    intensity : {"light", "moderate", "severe"}
        Preset W20 of 15, 30 or 45 kt, used when ``w20_mps`` is None.
    seed : int, optional
        Seed of the ``numpy.random.Generator`` (PCG64). When None a fresh seed is
        drawn from the OS and recorded in :attr:`seed`, so every run can be replayed.
    airspeed_mps : float, optional
        Nominal airspeed, m/s (> 0): the default for :meth:`sample`, :meth:`psd` and
        for :meth:`advance` when its ``airspeed`` is None.
    heading_rad : float
        Heading of the ``u`` axis, rad from North towards East (may be reassigned at
        any time to follow the aircraft).

    Attributes
    ----------
    intensity : str
        The preset name, or "custom" when ``w20_mps`` was given.
    seed : int
        The seed used; :meth:`reset` restarts the same sequence.
    params : DrydenParameters
        Intensities (m/s) and scale lengths (m).
    sigma_u, sigma_v, sigma_w : float
        Intensities, m/s.
    length_u, length_v, length_w : float
        Scale lengths, m.
    airspeed_mps : float or None
        Nominal airspeed, m/s.
    heading_rad : float
        Heading of the u axis, rad.
    distance_m : float
        Distance flown through the air since reset, m.

    Notes
    -----
    ``velocity(t, position)`` returns the turbulence at the current state and ignores
    ``t`` and ``position``: the state is the turbulence along this aircraft's path,
    moved by :meth:`advance`. Each ``advance`` draws 5 standard normals (u, v, v, w, w);
    :meth:`sample` draws the same numbers in the same order, so the two give identical
    sequences for the same seed.
    """

    def __init__(
        self,
        height_m: float,
        w20_mps: float | None = None,
        intensity: str = "light",
        seed: int | None = None,
        airspeed_mps: float | None = None,
        heading_rad: float = 0.0,
    ) -> None:
        preset = w20_mps is None
        if w20_mps is None:
            if intensity not in INTENSITY_W20_KT:
                raise ValueError(
                    f"intensity: must be one of {sorted(INTENSITY_W20_KT)}, got {intensity!r}"
                )
            w20_mps = INTENSITY_W20_KT[intensity] * KT_MPS
        self.intensity = intensity if preset else "custom"
        self.params = dryden_parameters(height_m, w20_mps)
        if airspeed_mps is not None:
            airspeed_mps = check_finite("airspeed_mps", airspeed_mps, positive=True)
        self.airspeed_mps = airspeed_mps
        self.heading_rad = check_finite("heading_rad", heading_rad)
        self._cs = (math.nan, 1.0, 0.0)  # (heading, cos, sin) last used by velocity
        if seed is None:
            seed = int(np.random.SeedSequence().entropy)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed: must be a non-negative integer, got {seed!r}")
        self.seed = int(seed)
        p = self.params
        self._filters = (
            _FormingFilter(1, p.sigma_u, p.length_u),
            _FormingFilter(2, p.sigma_v, p.length_v),
            _FormingFilter(2, p.sigma_w, p.length_w),
        )
        # the three outputs y = C z of the five filter states (block diagonal)
        self._C = np.zeros((3, 5))
        for i, (f, (a, b)) in enumerate(zip(self._filters, ((0, 1), (1, 3), (3, 5)),
                                            strict=True)):
            self._C[i, a:b] = f.C
        self.reset()

    # --- parameters -------------------------------------------------------------------
    @property
    def sigma_u(self) -> float:
        """Longitudinal intensity, m/s."""
        return self.params.sigma_u

    @property
    def sigma_v(self) -> float:
        """Lateral intensity, m/s."""
        return self.params.sigma_v

    @property
    def sigma_w(self) -> float:
        """Vertical intensity, m/s."""
        return self.params.sigma_w

    @property
    def length_u(self) -> float:
        """Longitudinal scale length, m."""
        return self.params.length_u

    @property
    def length_v(self) -> float:
        """Lateral scale length, m."""
        return self.params.length_v

    @property
    def length_w(self) -> float:
        """Vertical scale length, m."""
        return self.params.length_w

    # --- state --------------------------------------------------------------------------
    def reset(self) -> None:
        """Restart the generator from :attr:`seed` and draw a stationary initial state."""
        self.rng = np.random.Generator(np.random.PCG64(self.seed))
        # [z (5: u, v2, v1, w2, w1), xi (5)]: the filter states and the draws of one step,
        # side by side for the one product of a step (advance)
        self._zx = np.zeros(10)
        xi = self.rng.standard_normal(5)
        f_u, f_v, f_w = self._filters
        z = self._zx[0:5]
        z[0:1] = f_u.P_sqrt @ xi[0:1]
        z[1:3] = f_v.P_sqrt @ xi[1:3]
        z[3:5] = f_w.P_sqrt @ xi[3:5]
        self._step: tuple[float, np.ndarray] | None = None
        self._uvw: np.ndarray | None = None
        self.distance_m = 0.0

    @property
    def uvw(self) -> np.ndarray:
        """Current turbulence (u, v, w) in the turbulence axes, m/s, shape (3,)."""
        if self._uvw is None:  # once per state: read at every plant step, changed by advance
            self._uvw = self._C @ self._zx[0:5]
        return self._uvw.copy()

    def _transition(self, ds: float) -> np.ndarray:
        """``[Ad | S]`` (5, 10) of the three filters for a step of ``ds`` m (block
        diagonal), kept until ``ds`` changes (with the airspeed: once per NMPC interval in
        the closed loop)."""
        if self._step is None or self._step[0] != ds:
            # _FormingFilter.transition of the three filters, written out: the first-order
            # one in floats (its 1x1 eigenvector is 1), the two second-order ones with one
            # stacked eigh (the same numbers as one eigh each)
            f_u, f_v, f_w = self._filters
            M = np.zeros((5, 10))
            a, p = math.exp(-(ds / f_u.length)), float(f_u.P[0, 0])
            M[0, 0], M[0, 5] = a, math.sqrt(max(p - (a * p) * a, 0.0))
            Q = np.empty((2, 2, 2))
            for k, f in enumerate((f_v, f_w)):
                r = ds / f.length
                Ad = math.exp(-r) * (np.eye(2) + f.N * r)
                Qd = f.P - Ad @ f.P @ Ad.T
                Q[k] = 0.5 * (Qd + Qd.T)
                M[1 + 2 * k:3 + 2 * k, 1 + 2 * k:3 + 2 * k] = Ad
            lam, vec = np.linalg.eigh(Q)
            S = vec * np.sqrt(np.clip(lam, 0.0, None))[:, None, :]
            M[1:3, 6:8], M[3:5, 8:10] = S[0], S[1]
            self._step = (ds, M)
        return self._step[1]

    def _axes(self) -> np.ndarray:
        c, s = math.cos(self.heading_rad), math.sin(self.heading_rad)
        # columns: u, v, w axes expressed in NED
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def velocity(self, t: float, position_ned: np.ndarray) -> np.ndarray:
        """Current turbulence velocity in NED, m/s (``t``, s, and position, m, unused)."""
        # _axes() @ uvw written out in floats: this runs at every plant step
        if self._uvw is None:
            self._uvw = self._C @ self._zx[0:5]
        u, v, w = self._uvw.tolist()
        h = self.heading_rad
        if self._cs[0] != h:  # the attribute may be reassigned at any time
            self._cs = (h, math.cos(h), math.sin(h))
        _, c, s = self._cs
        return np.array([c * u - s * v, s * u + c * v, w])

    def _airspeed(self, airspeed: float | None) -> float:
        if airspeed is None:
            if self.airspeed_mps is None:
                raise ValueError("airspeed: must be given (no airspeed_mps was set)")
            return self.airspeed_mps
        return check_finite("airspeed", airspeed, nonnegative=True)

    def advance(self, dt: float, position_ned: np.ndarray, airspeed: float | None) -> None:
        """Move the turbulence along the path by ``airspeed * dt``.

        Parameters
        ----------
        dt : float
            Time step, s (>= 0).
        position_ned : numpy.ndarray, shape (3,)
            Aircraft position (N, E, D), m (unused: the height is fixed at construction).
        airspeed : float or None
            Airspeed during the step, m/s (>= 0); None uses :attr:`airspeed_mps`.
        """
        dt = check_finite("dt", dt, nonnegative=True)
        ds = self._airspeed(airspeed) * dt
        if ds == 0.0:
            return
        zx = self._zx
        self.rng.standard_normal(out=zx[5:])  # the same 5 draws as standard_normal(5)
        # z <- Ad z + S xi, the three axes in one product (equal to the per-axis products
        # to rounding, ~1e-16 m/s: the sums are associated differently)
        zx[0:5] = self._transition(ds) @ zx
        self._uvw = None
        self.distance_m += ds

    def velocities(self, n: int, dt: float, airspeed: float | None) -> np.ndarray:
        """The NED velocities of ``n`` steps of ``dt`` at one airspeed, advancing the state.

        Row ``k`` is what :meth:`velocity` returns before the ``k``-th of ``n`` calls of
        ``advance(dt, ., airspeed)``; the state is left as those calls leave it. The same
        numbers to the last bit (the same draws, products and rotation), with one draw and
        no per-step call overhead: for a caller that holds the airspeed over several steps
        (the closed loop, over an NMPC interval).

        Parameters
        ----------
        n : int
            Steps (>= 1).
        dt : float
            Time step, s (>= 0).
        airspeed : float or None
            Airspeed during the steps, m/s (>= 0); None uses :attr:`airspeed_mps`.

        Returns
        -------
        numpy.ndarray, shape (n, 3)
            Turbulence velocities (N, E, D), m/s.
        """
        dt = check_finite("dt", dt, nonnegative=True)
        ds = self._airspeed(airspeed) * dt
        uvw = np.empty((n, 3))
        if self._uvw is None:
            self._uvw = self._C @ self._zx[0:5]
        uvw[0] = self._uvw
        if ds != 0.0:
            zx, M, C = self._zx, self._transition(ds), self._C
            xi = self.rng.standard_normal((n, 5))  # the draws of n advance() calls, in order
            for k in range(n):
                zx[5:] = xi[k]
                zx[0:5] = M @ zx
                if k + 1 < n:
                    uvw[k + 1] = C @ zx[0:5]
                self.distance_m += ds
            self._uvw = None
        else:
            uvw[1:] = uvw[0]
        h = self.heading_rad
        if self._cs[0] != h:
            self._cs = (h, math.cos(h), math.sin(h))
        _, c, s = self._cs
        out = np.empty((n, 3))
        out[:, 0] = c * uvw[:, 0] - s * uvw[:, 1]
        out[:, 1] = s * uvw[:, 0] + c * uvw[:, 1]
        out[:, 2] = uvw[:, 2]
        return out

    def sample(self, n: int, dt: float, airspeed: float | None = None) -> np.ndarray:
        """Generate ``n`` samples fast; same numbers as ``velocity`` + ``advance``.

        Equivalent to ``n`` times: record :attr:`uvw`, then ``advance(dt, ., airspeed)``.

        Parameters
        ----------
        n : int
            Number of samples (>= 1).
        dt : float
            Sample interval, s (> 0).
        airspeed : float, optional
            Constant airspeed, m/s (> 0); default :attr:`airspeed_mps`.

        Returns
        -------
        numpy.ndarray, shape (n, 3)
            (u, v, w) in the turbulence axes, m/s, at times 0, dt, ..., (n-1) dt from
            the current state. The state is left advanced by ``n`` steps.
        """
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"n: must be an integer >= 1, got {n!r}")
        dt = check_finite("dt", dt, positive=True)
        V = self._airspeed(airspeed)
        if V <= 0.0:
            raise ValueError(f"airspeed: must be > 0, got {V!r}")
        ds = V * dt
        xi = self.rng.standard_normal((n, 5))
        cols = ((0, 1), (1, 3), (3, 5))
        out = np.empty((n, 3))
        for i, (f, (a0, a1)) in enumerate(zip(self._filters, cols, strict=True)):
            Ad, S = f.transition(ds)
            forcing = xi[:, a0:a1] @ S.T  # (n, order)
            z0 = self._zx[a0:a1].copy()
            a = Ad[0, 0]
            # first state: z_{k+1} = a z_k + f_k
            nxt0 = lfilter([1.0], [1.0, -a], forcing[:, 0], zi=[a * z0[0]])[0]
            seq0 = np.concatenate(([z0[0]], nxt0[:-1]))
            if f.order == 1:
                out[:, i] = f.C[0] * seq0
                self._zx[a0] = nxt0[-1]
            else:
                # second state: z1_{k+1} = a z1_k + Ad[1,0] z2_k + f1_k
                drive = Ad[1, 0] * seq0 + forcing[:, 1]
                nxt1 = lfilter([1.0], [1.0, -a], drive, zi=[a * z0[1]])[0]
                seq1 = np.concatenate(([z0[1]], nxt1[:-1]))
                out[:, i] = f.C[0] * seq0 + f.C[1] * seq1
                self._zx[a0:a1] = nxt0[-1], nxt1[-1]
        self._uvw = None
        self.distance_m += n * ds
        return out

    def psd(self, omega: np.ndarray | float, airspeed: float | None = None) -> np.ndarray:
        """Analytic one-sided PSDs of (u, v, w).

        Parameters
        ----------
        omega : float or numpy.ndarray
            Angular frequency, rad/s.
        airspeed : float, optional
            Airspeed, m/s (> 0); default :attr:`airspeed_mps`.

        Returns
        -------
        numpy.ndarray, shape (len(omega), 3)
            PSD, (m/s)^2 per rad/s.
        """
        V = self._airspeed(airspeed)
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        p = self.params
        return np.column_stack(
            [
                dryden_psd(w, p.sigma_u, p.length_u, V, True),
                dryden_psd(w, p.sigma_v, p.length_v, V, False),
                dryden_psd(w, p.sigma_w, p.length_w, V, False),
            ]
        )

    def stationary_variance(self) -> np.ndarray:
        """Exact stationary variances of (u, v, w) of the filters, (m/s)^2, shape (3,)."""
        return np.array([float(f.C @ f.P @ f.C) for f in self._filters])

    def __repr__(self) -> str:
        p = self.params
        return (
            f"DrydenTurbulence(height_m={p.height_m!r}, w20_mps={p.w20_mps!r}, "
            f"seed={self.seed!r}, airspeed_mps={self.airspeed_mps!r}, "
            f"heading_rad={self.heading_rad!r})"
        )
