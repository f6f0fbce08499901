"""Sums of wind models."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from morphnav.wind.base import WindBase, WindModel, check_finite, check_positions

__all__ = ["WindSum"]


class WindSum(WindBase):
    """The sum of several wind models (e.g. constant + front + turbulence).

    ``velocity`` is the sum of the components' velocities; ``advance`` and ``reset``
    are passed to every component, in order. Nested sums are flattened, so
    ``(a + b) + c`` has the three components ``[a, b, c]``.

    Parameters
    ----------
    components : iterable of WindModel
        The models to add (at least one).

    Attributes
    ----------
    components : list of WindModel
        The flattened list of models.
    """

    def __init__(self, components: Iterable[WindModel]) -> None:
        flat: list[WindModel] = []
        for i, c in enumerate(components):
            if isinstance(c, WindSum):
                flat.extend(c.components)
            elif isinstance(c, WindModel):
                flat.append(c)
            else:
                raise ValueError(
                    f"components[{i}]: must be a wind model (velocity, advance, reset), "
                    f"got {type(c).__name__}"
                )
        if not flat:
            raise ValueError("components: must hold at least one wind model")
        self.components = flat

    def velocity(self, t: float, position_ned: np.ndarray) -> np.ndarray:
        """Sum of the components' wind velocities (N, E, D), m/s, at t (s), position (m)."""
        out = np.zeros(3)
        for c in self.components:
            out = out + np.asarray(c.velocity(t, position_ned), dtype=float)
        return out

    def velocity_many(self, t: float, positions_ned: np.ndarray) -> np.ndarray:
        """Sum of the components' velocities at many positions.

        Components without ``velocity_many`` (stateful ones) are evaluated point by
        point.

        Parameters
        ----------
        t : float
            Time, s.
        positions_ned : array_like, shape (n, 3)
            Positions (N, E, D), m.

        Returns
        -------
        numpy.ndarray, shape (n, 3)
            Wind velocities (N, E, D), m/s.
        """
        p = check_positions("positions_ned", positions_ned)
        out = np.zeros_like(p)
        for c in self.components:
            many = getattr(c, "velocity_many", None)
            if many is not None:
                out += many(t, p)
            else:
                out += np.array([c.velocity(t, row) for row in p])
        return out

    def velocities(self, n: int, dt: float, airspeed: float | None) -> np.ndarray | None:
        """Sum of the components' ``velocities`` (N, E, D), m/s, over ``n`` steps of ``dt``
        (s) at ``airspeed`` (m/s), advancing them; None, advancing nothing, when a
        component has no ``velocities`` (its wind depends on where the aircraft flies).

        Returns
        -------
        numpy.ndarray, shape (n, 3), or None
        """
        many = [getattr(c, "velocities", None) for c in self.components]
        if any(m is None for m in many):
            return None
        out = np.zeros((n, 3))
        for m in many:  # in velocity's order
            out = out + m(n, dt, airspeed)
        return out

    def advance(self, dt: float, position_ned: np.ndarray, airspeed: float) -> None:
        """Advance every component by ``dt`` (s) at position (m) and airspeed (m/s)."""
        check_finite("dt", dt, nonnegative=True)
        for c in self.components:
            c.advance(dt, position_ned, airspeed)

    def reset(self) -> None:
        """Reset every component to its t = 0 state."""
        for c in self.components:
            c.reset()

    def __repr__(self) -> str:
        return f"WindSum({self.components!r})"
