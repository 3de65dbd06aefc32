"""Admittance law: the EE reference yields to the measured contact wrench (Gattringer et al. 2021, eq. 32).

Eq. (32) as printed, Λ_d ΔV̇ + D_d ΔV + K_d Δz = h_E,ext, takes Δz = actual − desired but
ΔV = desired − actual, and h_E,ext as the wrench the EE exerts on the environment (eq. 28).
Made consistent here with one offset and one wrench:

    e = z_c - z_d         (commanded minus nominal EE pose, [θ; p] in W),
    M ë + D ė + K e = F - F_ref,

F the environment's wrench on the EE at Eo in W, [τ; f] (Drake's contact force on the EE;
minus the paper's h_E,ext), F_ref a force reference. A push in +x moves the commanded EE
in +x: the EE gives way. The commanded pose z_c = z_d + e goes to the inner loop
(differential IK and the joint position loop).

Per axis [rx, ry, rz, x, y, z] (Drake order): M, D, K (diagonal), and whether the axis is
compliant (``axes``: an unselected axis holds its offset, zero unless it was compliant before,
i.e. position control, as the paper's vertical axis during insertion). ``SetAxes`` switches axes
mid-run (force control on in some subtasks, off in others) without a jump: an axis switched off
keeps the offset it had and stops moving. Compliance about an axis only makes sense where the wrench
source can observe it (a reduced base sensor sees no EE moment: select translations only).

Sampled every ``period`` [s] with semi-implicit Euler (v⁺ = v + h a, e⁺ = e + h v⁺; stable for
h·sqrt(K/M) < 2 with D ≥ 0). Before the dynamics the measured wrench passes a per-component
deadband (|F| ≤ db reads 0, above it F − sign(F)·db, continuous) and a first-order low-pass
(``filter_hz``; 0 = none). |ė| is clamped to ``velocity_limit`` per axis; ``limited`` says
where. M, D, K and the axes are Context parameters: ``SetGains`` changes them mid-run without
a jump in the output (e is state; only its dynamics change: bumpless).

A sensor fault stops the law: when ``wrench_valid`` reads 0 or the measured wrench is not finite (a dead,
stuck or saturated channel upstream), the law latches ``sensor_fault``, stops its velocity and never takes
the bad sample into its state. With ``nominal_pose`` connected it holds the commanded pose z_c = z_d + e
where it was at the last valid tick (e follows z_c,hold − z_d, so a nominal path that goes on moving does
not move the robot: the robot stops where it is); without it, e holds. The latch stays set until
``ClearSensorFault`` (a real cell restarts after an operator has looked).

Input ports:
    measured_wrench: F [τ (N·m); f (N)] at Eo in W (6).
    wrench_reference: F_ref (6); zero if unconnected.
    wrench_valid: 1.0 while the measured wrench may be used (1); always if unconnected.
    nominal_pose: z_d [θ (rad); p (m)] (6), the nominal reference the offset is added to; unconnected: the
        fault holds e instead of z_c.

Output ports:
    pose_offset: e [θ (rad); p (m)] (6), held.
    offset_velocity: ė [rad/s; m/s] (6), held.
    limited: 1.0 per axis where the velocity limit clamped ė at the last tick.
    sensor_fault: 1.0 from the first invalid tick on (latched).

Examples:
    >>> import numpy as np
    >>> from basesense.systems.admittance_law import AdmittanceLaw
    >>> law = AdmittanceLaw(mass=np.full(6, 2.0), damping=np.full(6, 200.0), stiffness=np.full(6, 1e3),
    ...                     axes=[0, 0, 0, 1, 1, 0], period=4e-4)
    >>> law.GetOutputPort("pose_offset").size()
    6
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


class AdmittanceLaw(LeafSystem):
    """Sampled admittance per axis; see the module docstring.

    Args:
        mass: M per axis [kg·m² (3), kg (3)] (> 0).
        damping: D per axis [N·m·s/rad, N·s/m] (>= 0).
        stiffness: K per axis [N·m/rad, N/m] (>= 0).
        axes: 1 where the axis is compliant, 0 where it is position-controlled (6).
        period: Sampling period [s].
        deadband: Per-component deadband of the measured wrench [N·m, N] (6); default 0.
        filter_hz: First-order low-pass of the measured wrench [Hz]; 0: none.
        velocity_limit: |ė| bound per axis [rad/s, m/s] (6); default unbounded.
    """

    def __init__(
        self, mass, damping, stiffness, axes, period: float, deadband=None, filter_hz: float = 0.0, velocity_limit=None
    ):
        super().__init__()
        self._axes = np.asarray(axes, float).ravel()
        gains = [np.asarray(g, float).ravel() for g in (mass, damping, stiffness)]
        self._db = np.zeros(6) if deadband is None else np.asarray(deadband, float).ravel()
        self._vmax = np.full(6, np.inf) if velocity_limit is None else np.asarray(velocity_limit, float).ravel()
        for name, v in (
            ("mass", gains[0]),
            ("damping", gains[1]),
            ("stiffness", gains[2]),
            ("axes", self._axes),
            ("deadband", self._db),
            ("velocity_limit", self._vmax),
        ):
            if v.size != 6:
                raise ValueError(f"AdmittanceLaw: {name} needs 6 entries [rx, ry, rz, x, y, z], got {v.size}")
        self._check_gains(*gains)
        if not set(self._axes) <= {0.0, 1.0}:
            raise ValueError("AdmittanceLaw: axes entries must be 0 (position) or 1 (compliant)")
        if np.any(self._db < 0) or np.any(~(self._vmax > 0)):
            raise ValueError("AdmittanceLaw: deadband must be >= 0 and velocity_limit > 0")
        self._h = float(period)
        if not self._h > 0 or not filter_hz >= 0:
            raise ValueError("AdmittanceLaw: period must be > 0 and filter_hz >= 0")
        self._alpha = 1.0 if filter_hz == 0 else 1.0 - np.exp(-2 * np.pi * filter_hz * self._h)
        self._gains_index = self.DeclareNumericParameter(BasicVector(np.concatenate(gains)))
        self._axes_index = self.DeclareNumericParameter(BasicVector(self._axes))
        self._F = self.DeclareVectorInputPort("measured_wrench", 6)
        self._F_ref = self.DeclareVectorInputPort("wrench_reference", 6)
        self._valid = self.DeclareVectorInputPort("wrench_valid", 1)
        self._nominal = self.DeclareVectorInputPort("nominal_pose", 6)
        self._offset = self.DeclareDiscreteState(6)
        self._velocity = self.DeclareDiscreteState(6)
        self._filtered = self.DeclareDiscreteState(6)
        self._limited = self.DeclareDiscreteState(6)
        self._fault = self.DeclareDiscreteState(1)
        self._held = self.DeclareDiscreteState(6)  # z_c (or e) at the last valid tick
        self.DeclarePeriodicDiscreteUpdateEvent(self._h, 0.0, self._update)
        self.DeclareStateOutputPort("pose_offset", self._offset)
        self.DeclareStateOutputPort("offset_velocity", self._velocity)
        self.DeclareStateOutputPort("limited", self._limited)
        self.DeclareStateOutputPort("sensor_fault", self._fault)

    @staticmethod
    def _check_gains(M, D, K) -> None:
        if np.any(~(M > 0)) or np.any(~(D >= 0)) or np.any(~(K >= 0)):
            raise ValueError("AdmittanceLaw: mass must be > 0, damping and stiffness >= 0 (finite)")

    def SetGains(self, context, mass, damping, stiffness) -> None:
        """Changes M, D, K in ``context`` (bumpless: the offset carries on from its current value)."""
        gains = [np.asarray(g, float).ravel() for g in (mass, damping, stiffness)]
        self._check_gains(*gains)
        context.get_mutable_numeric_parameter(self._gains_index).SetFromVector(np.concatenate(gains))

    def SetAxes(self, context, axes) -> None:
        """Selects the compliant axes in ``context`` (1 compliant, 0 position-controlled) [rx, ry, rz, x, y, z];
        bumpless: an axis switched off holds its current offset."""
        a = np.asarray(axes, float).ravel()
        if a.size != 6 or not set(a) <= {0.0, 1.0}:
            raise ValueError("AdmittanceLaw.SetAxes: axes needs 6 entries, each 0 (position) or 1 (compliant)")
        context.get_mutable_numeric_parameter(self._axes_index).SetFromVector(a)

    def ClearSensorFault(self, context) -> None:
        """Releases the sensor-fault latch in ``context`` (the offset carries on from where it was held)."""
        context.get_mutable_discrete_state(self._fault).SetFromVector([0.0])

    def _hold(self, context, discrete_state) -> None:
        """The fallback of an invalid tick (module docstring): latch, stop, hold z_c (or e)."""
        e = context.get_discrete_state(self._offset).get_value()
        nominal = self._nominal.Eval(context) if self._nominal.HasValue(context) else None
        if context.get_discrete_state(self._fault).get_value()[0] < 0.5:
            discrete_state.get_mutable_vector(self._fault).SetFromVector([1.0])
            held = e + nominal if nominal is not None else e
            discrete_state.get_mutable_vector(self._held).SetFromVector(held)
        else:
            held = context.get_discrete_state(self._held).get_value()
        discrete_state.get_mutable_vector(self._offset).SetFromVector(held - nominal if nominal is not None else held)
        discrete_state.get_mutable_vector(self._velocity).SetFromVector(np.zeros(6))
        discrete_state.get_mutable_vector(self._limited).SetFromVector(np.zeros(6))

    def Deadband(self, F: np.ndarray) -> np.ndarray:
        """The deadbanded wrench: 0 within ±db, F − sign(F)·db outside."""
        return np.sign(F) * np.maximum(np.abs(F) - self._db, 0.0)

    def _update(self, context, discrete_state) -> None:
        F_raw = self._F.Eval(context)
        valid = not self._valid.HasValue(context) or self._valid.Eval(context)[0] > 0.5
        if context.get_discrete_state(self._fault).get_value()[0] > 0.5 or not valid or not np.all(np.isfinite(F_raw)):
            self._hold(context, discrete_state)
            return
        g = context.get_numeric_parameter(self._gains_index).get_value()
        M, D, K = g[:6], g[6:12], g[12:]
        F = self.Deadband(F_raw)
        F_ref = self._F_ref.Eval(context) if self._F_ref.HasValue(context) else np.zeros(6)
        F_f = context.get_discrete_state(self._filtered).get_value()
        F_f = F_f + self._alpha * (F - F_f)
        e = context.get_discrete_state(self._offset).get_value()
        v = context.get_discrete_state(self._velocity).get_value()
        a = (F_f - F_ref - D * v - K * e) / M
        v_new = v + self._h * a
        limited = np.abs(v_new) > self._vmax
        axes = context.get_numeric_parameter(self._axes_index).get_value()
        v_new = np.clip(v_new, -self._vmax, self._vmax) * axes
        e_new = e + self._h * v_new
        discrete_state.get_mutable_vector(self._offset).SetFromVector(e_new)
        discrete_state.get_mutable_vector(self._velocity).SetFromVector(v_new)
        discrete_state.get_mutable_vector(self._filtered).SetFromVector(F_f)
        discrete_state.get_mutable_vector(self._limited).SetFromVector((limited & (axes > 0)).astype(float))
