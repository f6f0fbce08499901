"""A constant, uniform wind."""

from __future__ import annotations

import numpy as np

from morphnav.wind.base import WindBase, check_finite, check_positions, check_vec3

__all__ = ["ConstantWind"]


class ConstantWind(WindBase):
    """The same wind velocity everywhere and at all times.

    Parameters
    ----------
    north, east, down : float
        Wind velocity components in NED, m/s (the velocity of the air mass; a wind
        "from the west" has ``east > 0``).

    Attributes
    ----------
    vector : numpy.ndarray, shape (3,)
        The wind velocity (N, E, D), m/s (a copy is returned by :meth:`velocity`).

    Examples
    --------
    >>> ConstantWind(0.0, 5.0, 0.0).velocity(0.0, np.zeros(3)).tolist()
    [0.0, 5.0, 0.0]
    """

    def __init__(self, north: float = 0.0, east: float = 0.0, down: float = 0.0) -> None:
        self.vector = np.array(
            [
                check_finite("north", north),
                check_finite("east", east),
                check_finite("down", down),
            ]
        )

    @classmethod
    def from_vector(cls, velocity_ned: object) -> ConstantWind:
        """Build from a (3,) NED velocity, m/s.

        Parameters
        ----------
        velocity_ned : array_like, shape (3,)
            Wind velocity (N, E, D), m/s.

        Returns
        -------
        ConstantWind
        """
        v = check_vec3("velocity_ned", velocity_ned)
        return cls(*v)

    def velocity(self, t: float, position_ned: np.ndarray) -> np.ndarray:
        """Wind velocity, m/s (N, E, D), independent of ``t`` (s) and position (m)."""
        return self.vector.copy()

    def velocities(self, n: int, dt: float, airspeed: float | None) -> np.ndarray:
        """The velocity (N, E, D), m/s, at each of ``n`` steps of ``dt`` (s): the same.

        The interface of :meth:`DrydenTurbulence.velocities` (``airspeed``, m/s, unused):
        a wind that does not depend on where the aircraft flies.

        Returns
        -------
        numpy.ndarray, shape (n, 3)
        """
        return np.tile(self.vector, (n, 1))

    def velocity_many(self, t: float, positions_ned: np.ndarray) -> np.ndarray:
        """Wind velocity at many positions.

        Parameters
        ----------
        t : float
            Time, s (unused).
        positions_ned : array_like, shape (n, 3)
            Positions (N, E, D), m.

        Returns
        -------
        numpy.ndarray, shape (n, 3)
            Wind velocities (N, E, D), m/s.
        """
        p = check_positions("positions_ned", positions_ned)
        return np.tile(self.vector, (p.shape[0], 1))

    def __repr__(self) -> str:
        n, e, d = self.vector
        return f"ConstantWind(north={n!r}, east={e!r}, down={d!r})"
