"""Position-based force control by the computation of the desired pose (Lange et al., eq. 23).

The law is a geometric relation, not an integrator: with the pose x and the wrench f measured
together, and Ĉ the assumed compliance of robot, sensor and environment,

    x_d = x + Ĉ (f − f_d)                                                       (23)

puts the TCP where the contact presses with f_d (x_∞ = x_e − C f_d, eq. 27, for any Ĉ the loop
is stable with: 0 < Ĉ < 2C behind an ideal position loop G(z) = z⁻¹). Sign convention (the
paper's): f is the environment's wrench on the TCP, what the sensor reads (pressing down on a
table at z_e gives x_z < z_e and f_z > 0, upward), so that f = C⁻¹ (x_e − x) with C, Ĉ
positive definite, and x_d = x_e − C f_d lies inside the surface.

Per tick (period h), in this order:
- ``lag``: with 1, the wrench used is the one measured one tick earlier (condition 2 of §III-B
  violated on purpose, to show what it is for: the limit drops to Ĉ = C);
- impact (§III-C): at the first tick with |f| above ``contact_threshold`` after free motion, the
  sample is discarded and x_d = x is held (eq. 28), if |f| > |f_d|;
- parallel control (eq. 29): x_d(k+1) = x_d(k) + x_r(k+1) − x_r(k) carries the reference
  trajectory's increments; the sensed components (``sensed``, eq. 33) are re-anchored by (23)
  every tick in contact, the others follow x_r(k+1) directly;
- contact search (eq. 32): in free motion, once the TCP is as deep as the expected contact pose
  x̂_e along the desired deflection d = −Ĉ f_d (x·d ≥ x̂_e·d, eq. 32 in this sign convention),
  x_d and x̂_e advance by ``search_step`` along d per tick, until contact or ``max_search`` in
  total; then the search stops and ``search_exhausted`` says so.

Input ports:
    pose: x, measured TCP pose [m, rad] (n), at the same instant as ``wrench``.
    wrench: f, the environment's wrench on the TCP [N, N·m] (n).
    reference: x_r, reference trajectory [m, rad] (n); constant x_r(0) if unconnected.
    wrench_desired: f_d [N, N·m] (n).

Output ports:
    pose_desired: x_d(k) (n). With ``held_output`` (what a real controller cycle does), the value the
        tick's update computed, held for the period: a position loop that samples at the same instant reads
        the previous x_d there and this one from its next tick on. Without it, computed from the current
        inputs (direct feedthrough): a faster position loop then re-reads the law between its ticks, on
        the measurements of that instant.
    in_contact: 1.0 while |f| exceeds the threshold (after the impact tick).
    search_exhausted: 1.0 once the search has run ``max_search`` without contact.

Examples:
    >>> import numpy as np
    >>> from basesense.systems.position_based_force_control import PositionBasedForceControl
    >>> pbfc = PositionBasedForceControl(np.array([[3e-6]]), period=4e-3, x0=[0.1])
    >>> pbfc.GetOutputPort("pose_desired").size()
    1
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


class PositionBasedForceControl(LeafSystem):
    """Eq. (23) with lag, impact handling, parallel control and contact search; see the module docstring.

    Args:
        C_hat: Assumed compliance Ĉ (n x n) [m/N, rad/(N·m)].
        period: Control period h [s].
        x0: Initial desired pose (n).
        sensed: 1 per force-controlled component, 0 for position-only (n); default all.
        lag: 0 (pose and wrench together) or 1 (wrench one tick late).
        contact_threshold: |f| above which the TCP is in contact [N]; 0 treats any force as contact.
        search_step: Pose increment per tick of the contact search [m] (0: no search).
        max_search: Longest total search [m].
        expected_contact: x̂_e, where contact is expected (n); default x0.
        impact_handling: Discard the first sample after a collision (eq. 28).
        held_output: Hold x_d for the period (module docstring); False: direct feedthrough.
        tick: The rate [s] its update event is declared at, a whole fraction of ``period`` (the law acts at
            the ticks that are multiples of ``period``, by the tick count of the time); None: ``period``.
            Give the position loop's own tick, so that the law's instants are exactly the loop's: two
            periodic events of 4 ms and 400 µs fall an ulp apart at 19 % of the 4 ms instants, and the
            simulator would then order the law and the loop by rounding.
    """

    def __init__(
        self,
        C_hat,
        period: float,
        x0,
        sensed=None,
        lag: int = 0,
        contact_threshold: float = 0.0,
        search_step: float = 0.0,
        max_search: float = 0.0,
        impact_handling: bool = True,
        expected_contact=None,
        held_output: bool = False,
        tick: float | None = None,
    ):
        super().__init__()
        self._C = np.atleast_2d(np.asarray(C_hat, float))
        n = self._C.shape[0]
        if self._C.shape != (n, n):
            raise ValueError("PositionBasedForceControl: C_hat must be square")
        x0 = np.asarray(x0, float).ravel()
        self._sensed = np.ones(n) if sensed is None else np.asarray(sensed, float).ravel()
        if x0.size != n or self._sensed.size != n or not set(self._sensed) <= {0.0, 1.0}:
            raise ValueError("PositionBasedForceControl: x0 and sensed need n entries (sensed: 0 or 1)")
        if lag not in (0, 1) or not period > 0 or contact_threshold < 0 or search_step < 0 or max_search < 0:
            raise ValueError("PositionBasedForceControl: need lag 0|1, period > 0 and nonnegative thresholds")
        self._n, self._h, self._lag = n, float(period), int(lag)
        self._tick = self._h if tick is None else float(tick)
        ratio = self._h / self._tick if self._tick > 0 else np.nan
        if not (np.isfinite(ratio) and ratio >= 1 and abs(ratio - round(ratio)) < 1e-9):
            raise ValueError(
                f"PositionBasedForceControl: tick {tick} must divide period {period} a whole number of times"
            )
        self._ticks_per_period = int(round(ratio))
        self._threshold, self._search_step, self._max = float(contact_threshold), float(search_step), float(max_search)
        self._impact = bool(impact_handling)
        self._x = self.DeclareVectorInputPort("pose", n)
        self._f = self.DeclareVectorInputPort("wrench", n)
        self._xr = self.DeclareVectorInputPort("reference", n)
        self._fd = self.DeclareVectorInputPort("wrench_desired", n)
        x_e = x0 if expected_contact is None else np.asarray(expected_contact, float).ravel()
        # State: [x_d (n), previous x_r (n), previous f (n), in contact, searched length, exhausted, x̂_e (n)].
        self._state = self.DeclareDiscreteState(BasicVector(np.r_[x0, x0, np.zeros(n), 0.0, 0.0, 0.0, x_e]))
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(self._tick, 0.0, self._update)
        if held_output:  # the tick's x_d, held for the period (no feedthrough)
            self.DeclareVectorOutputPort(
                "pose_desired", n, lambda c, o: o.SetFromVector(self._get(c)[:n]), {self.xd_ticket()}
            )
        else:  # x_d(k) from the current measurements (direct feedthrough)
            self.DeclareVectorOutputPort("pose_desired", n, lambda c, o: o.SetFromVector(self._step(c)[:n]))
        self.DeclareVectorOutputPort(
            "in_contact", 1, lambda c, o: o.SetFromVector([self._get(c)[3 * n]]), {self.xd_ticket()}
        )
        self.DeclareVectorOutputPort(
            "search_exhausted", 1, lambda c, o: o.SetFromVector([self._get(c)[3 * n + 2]]), {self.xd_ticket()}
        )

    def TicksPerCycle(self) -> int:
        """Update ticks per law period (1 unless ``tick`` divides the period): a linearization of a diagram
        holding this law covers that many ticks (``LinearizeSampled``'s ``ticks``)."""
        return self._ticks_per_period

    def _get(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).get_value()

    def SetState(self, context, x_d, x_r, f) -> None:
        """Sets x_d [m] and the previous reference [m] and wrench [N] (e.g. a linearization's operating point)."""
        s = self._get(context).copy()
        n = self._n
        s[:n], s[n : 2 * n], s[2 * n : 3 * n] = x_d, x_r, f
        s[3 * n] = float(np.linalg.norm(f) > self._threshold)
        context.SetDiscreteState(self._state, s)

    def Law(self, x: np.ndarray, f: np.ndarray, f_d: np.ndarray) -> np.ndarray:
        """Eq. (23): x + Ĉ (f − f_d)."""
        return x + self._C @ (f - f_d)

    def _initialize(self, context, discrete_state) -> None:
        """The previous reference and wrench start as the first ones (no step at t = 0)."""
        s = self._get(context).copy()
        n = self._n
        if self._xr.HasValue(context):
            s[n : 2 * n] = self._xr.Eval(context)
        s[2 * n : 3 * n] = self._f.Eval(context)
        s[3 * n] = float(np.linalg.norm(s[2 * n : 3 * n]) > self._threshold)
        discrete_state.get_mutable_vector(self._state).SetFromVector(s)

    def _update(self, context, discrete_state) -> None:
        if int(round(context.get_time() / self._tick)) % self._ticks_per_period:
            return  # between the law's instants: the state stays
        discrete_state.get_mutable_vector(self._state).SetFromVector(self._step(context))

    def _step(self, context) -> np.ndarray:
        """The state after this tick's measurements (its first n entries: x_d(k))."""
        n, s = self._n, self._get(context).copy()
        x_d, xr_prev, f_prev = s[:n], s[n : 2 * n], s[2 * n : 3 * n]
        contact, searched, exhausted = s[3 * n], s[3 * n + 1], s[3 * n + 2]
        x, f_now, f_d = self._x.Eval(context), self._f.Eval(context), self._fd.Eval(context)
        x_r = self._xr.Eval(context) if self._xr.HasValue(context) else xr_prev
        f = f_prev if self._lag else f_now
        touching = np.linalg.norm(f_now) > self._threshold
        dx_r = x_r - xr_prev
        sensed = self._sensed > 0
        if touching and not contact and self._impact and np.linalg.norm(f_now) > np.linalg.norm(f_d):
            x_d = np.where(sensed, x, x_r)  # eq. (28): the impact sample is discarded
        elif touching:
            x_d = np.where(sensed, self.Law(x, f, f_d) + dx_r, x_r)  # eqs. (23), (29), (33)
        else:
            step = np.zeros(n)
            d = -self._C @ f_d  # the desired deflection, into the surface
            x_e = s[3 * n + 3 :]
            if self._search_step > 0 and not exhausted and np.linalg.norm(d) > 0 and (x - x_e) @ d >= 0:
                step = self._search_step * d / np.linalg.norm(d)  # eq. (32)
                s[3 * n + 3 :] = x_e + step
                searched += self._search_step
                exhausted = float(searched >= self._max - 1e-15)
            x_d = np.where(sensed, x_d + dx_r + step, x_r)
        s[:n], s[n : 2 * n], s[2 * n : 3 * n] = x_d, x_r, f_now
        s[3 * n], s[3 * n + 1], s[3 * n + 2] = float(touching), searched, exhausted
        return s
