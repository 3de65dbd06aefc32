"""TCP reference paths as an industrial trajectory generator makes them: straight legs with a
trapezoidal speed profile (acceleration-limited ramps, a cruise at the leg's speed), dwells
between them.

A reference that steps its velocity (a first-order hold through waypoints) makes the arm's
inertia jerk the base: the quasi-static compensation of a base sensor cannot know that wrench,
and the EE solver reports it as contact (100 N spikes were seen at each start and stop of a
20 mm/s move of the TX90L). Each leg here moves along the straight line from its start pose
to its end pose (position [m] and rotation vector [rad], six numbers) with path speed ``speed``
reached at ``acceleration`` [m/s²]; a leg too short to reach it runs a triangular profile. The
result is a cubic Hermite PiecewisePolynomial, exact for these piecewise-quadratic profiles.

Examples:
    >>> import numpy as np
    >>> from basesense.systems.tcp_path import TcpPath
    >>> path = TcpPath(np.zeros(6), t0=0.1)
    >>> _ = path.move_to(np.r_[0.0, 0.0, -0.01, 0, 0, 0], speed=0.01, acceleration=0.1).dwell(0.2)
    >>> traj = path.trajectory()
    >>> round(traj.end_time(), 3), round(float(traj.value(traj.end_time())[2, 0]), 4)
    (1.4, -0.01)
"""

import numpy as np
from pydrake.trajectories import PiecewisePolynomial


class TcpPath:
    """A sequence of legs from a start pose held until ``t0`` [s]; see the module docstring.

    The path is the 6-vector [p (m); θ (rad)]; ``speed`` and ``acceleration`` apply to the norm of its
    first three entries when they move, else to the rotation's [rad/s, rad/s²].
    """

    def __init__(self, start, t0: float = 0.0):
        start = np.asarray(start, float).ravel()
        if start.size != 6:
            raise ValueError("TcpPath: a pose is 6 numbers, [p (m); θ (rad)]")
        self._t, self._x, self._v = [0.0], [start], [np.zeros(6)]
        if t0 > 0:
            self.dwell(t0)

    @property
    def time(self) -> float:
        """End time of the path so far [s]."""
        return self._t[-1]

    @property
    def pose(self) -> np.ndarray:
        """End pose of the path so far (6)."""
        return self._x[-1].copy()

    def _knot(self, t: float, x: np.ndarray, v: np.ndarray) -> None:
        self._t.append(t)
        self._x.append(np.asarray(x, float))
        self._v.append(np.asarray(v, float))

    def dwell(self, duration: float) -> "TcpPath":
        """Holds the current pose for ``duration`` [s]."""
        if duration > 0:
            self._knot(self.time + duration, self.pose, np.zeros(6))
        return self

    def move_to(
        self, target, speed: float | None = None, acceleration: float = 0.1, duration: float | None = None
    ) -> "TcpPath":
        """A straight leg to ``target`` (6): at ``speed`` with ramps at ``acceleration``, or, given
        ``duration`` [s] instead, a triangular profile taking that long."""
        a_pose, b_pose = self.pose, np.asarray(target, float).ravel()
        d = b_pose - a_pose
        L = np.linalg.norm(d[:3]) if np.linalg.norm(d[:3]) > 0 else np.linalg.norm(d[3:])
        if L == 0:
            return self.dwell(duration or 0.0)
        if duration is not None:
            if not duration > 0:
                raise ValueError("TcpPath.move_to: duration must be > 0")
            v_peak, t_ramp = 2 * L / duration, duration / 2
        else:
            if not (speed and speed > 0 and acceleration > 0):
                raise ValueError("TcpPath.move_to: speed and acceleration must be > 0")
            v_peak = speed if L >= speed**2 / acceleration else np.sqrt(L * acceleration)
            t_ramp = v_peak / acceleration
        T = L / v_peak + t_ramp
        u, t = d / L, self.time
        s_ramp = 0.5 * v_peak * t_ramp  # path length covered by one ramp
        self._knot(t + t_ramp, a_pose + u * s_ramp, u * v_peak)
        if T - t_ramp > t_ramp + 1e-12:
            self._knot(t + T - t_ramp, b_pose - u * s_ramp, u * v_peak)
        self._knot(t + T, b_pose, np.zeros(6))
        return self

    def trajectory(self) -> PiecewisePolynomial:
        """The path as a cubic Hermite PiecewisePolynomial (6 x 1)."""
        return PiecewisePolynomial.CubicHermite(self._t, np.array(self._x).T, np.array(self._v).T)
