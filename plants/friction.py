"""Joint friction: true sticking, asymmetric breakaway, viscous, Stribeck drop.

Model per joint (joint side, velocity v [rad/s]):

    sticking:  |τ_applied - c| <= e holds the joint still, with c = (τs⁻ - τs⁺)/2 and
               e = (τs⁺ + τs⁻)/2, so it breaks away at +τs⁺ or -τs⁻;
    sliding:   τ_f(v) = -sgn(v) [τc± + (τs± - τc±) exp(-(v/vs)²)] - b v.

How it is built so that SAP integrates it implicitly (CONVENTIONS.md, compliance and
friction): a second actuator on each joint with PD gains and effort limit e. Its kp is a
presliding stiffness e / δ_pre (δ_pre the presliding displacement at breakaway) about an
anchor angle, its kd = kp·t_d. ``FrictionAnchor`` (below) moves the anchor with the joint
while the actuator is at its limit (sliding) and holds it otherwise (sticking): an
elasto-plastic (Dahl-like) stiction with no creep. The constant asymmetry c and the
Stribeck term (zero at v = 0, smooth) are the only explicit parts, applied as
generalized forces; viscous friction b is joint damping (implicit).

``stick_model: damper`` drops the anchor (kp = 0, large kd): no Python system, but the
joint creeps at τ/kd_eff below breakaway, with kd_eff capped by SAP's regularization
(≈ 4e3·I/δt): use it only where creep does not matter (the built-in-PD benchmark).

Examples:
    >>> from basesense.plants.friction import LoadFrictionConfig
    >>> cfg = LoadFrictionConfig("puma560")
    >>> round(cfg.breakaway_pos[0] + cfg.breakaway_neg[0], 1)
    11.0
"""

from dataclasses import dataclass, field

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.common.yaml import yaml_load_typed
from pydrake.symbolic import MakeVectorVariable, exp, if_then_else
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.primitives import SymbolicVectorSystem
from pydrake.systems.scalar_conversion import TemplateSystem

from basesense.plants.arm_profile import LoadArm
from basesense.plants.validation import ConfigError, check_choice, check_scalar, check_vector


@dataclass
class FrictionConfig:
    """Friction parameters of the six joints, joint side.

    Attributes:
        breakaway_pos: Static (breakaway) torque for motion in +q [N·m].
        breakaway_neg: Static torque magnitude for motion in -q [N·m].
        coulomb_pos: Sliding (Coulomb) level for v > 0 [N·m], <= breakaway_pos.
        coulomb_neg: Sliding level magnitude for v < 0 [N·m], <= breakaway_neg.
        viscous: Viscous coefficient b [N·m·s/rad].
        stribeck_velocity: vs of the Stribeck drop [rad/s].
        presliding_displacement: Elastic displacement at breakaway δ_pre [rad].
        stick_damping_time: t_d: kd = kp · t_d of the friction actuator [s].
        stick_model: ``anchor`` (elasto-plastic, no creep) or ``damper`` (kd only).
        damper_gain: kd of the friction actuator when stick_model is damper [N·m·s/rad].
    """

    breakaway_pos: list[float] = field(default_factory=lambda: [0.0] * 6)
    breakaway_neg: list[float] = field(default_factory=lambda: [0.0] * 6)
    coulomb_pos: list[float] = field(default_factory=lambda: [0.0] * 6)
    coulomb_neg: list[float] = field(default_factory=lambda: [0.0] * 6)
    viscous: list[float] = field(default_factory=lambda: [0.0] * 6)
    stribeck_velocity: list[float] = field(default_factory=lambda: [0.01] * 6)
    presliding_displacement: float = 2e-5
    stick_damping_time: float = 4e-3
    stick_model: str = "anchor"
    damper_gain: float = 1e7

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        names = ("breakaway_pos", "breakaway_neg", "coulomb_pos", "coulomb_neg", "viscous")
        for name in names:
            check_vector(f"friction.{name}", getattr(self, name), size=6, nonnegative=True)
        check_vector("friction.stribeck_velocity", self.stribeck_velocity, size=6, positive=True)
        check_scalar("friction.presliding_displacement", self.presliding_displacement, positive=True)
        check_scalar("friction.stick_damping_time", self.stick_damping_time, nonnegative=True)
        check_scalar("friction.damper_gain", self.damper_gain, positive=True)
        check_choice("friction.stick_model", self.stick_model, ("anchor", "damper"))
        for sign in ("pos", "neg"):
            s = np.asarray(getattr(self, f"breakaway_{sign}"))
            c = np.asarray(getattr(self, f"coulomb_{sign}"))
            bad = np.nonzero(c > s + 1e-12)[0]
            if bad.size:
                raise ConfigError(f"friction.coulomb_{sign}: joint {bad[0] + 1} exceeds breakaway_{sign}")

    def limit_and_bias(self) -> tuple[np.ndarray, np.ndarray]:
        """(e, c): friction actuator effort limit and constant bias per joint [N·m]."""
        sp, sn = np.asarray(self.breakaway_pos, float), np.asarray(self.breakaway_neg, float)
        return 0.5 * (sp + sn), 0.5 * (sn - sp)

    def has_friction(self) -> np.ndarray:
        """Per joint: True where a static friction actuator is needed."""
        e, _ = self.limit_and_bias()
        return e > 0

    def explicit_torque(self, v: np.ndarray) -> np.ndarray:
        """The explicit part: asymmetry bias plus Stribeck drop, at velocity v [N·m]."""
        return self.explicit_torque_function()(v)

    def explicit_torque_function(self):
        """``explicit_torque`` with the parameters' arrays formed once (what a system calls per step)."""
        _, c = self.limit_and_bias()
        vs = np.asarray(self.stribeck_velocity, float)
        drop_pos = np.asarray(self.breakaway_pos, float) - np.asarray(self.coulomb_pos, float)
        drop_neg = -(np.asarray(self.breakaway_neg, float) - np.asarray(self.coulomb_neg, float))

        def torque(v: np.ndarray) -> np.ndarray:
            return c + np.where(v >= 0, drop_pos, drop_neg) * (1.0 - np.exp(-((v / vs) ** 2)))

        return torque

    def sliding_torque(self, v: np.ndarray) -> np.ndarray:
        """Closed-form sliding friction τ_f(v) of the model (for tests and plots) [N·m]."""
        v = np.asarray(v, float)
        vs = np.asarray(self.stribeck_velocity, float)
        g = np.exp(-((v / vs) ** 2))
        sp, sn = np.asarray(self.breakaway_pos, float), np.asarray(self.breakaway_neg, float)
        cp, cn = np.asarray(self.coulomb_pos, float), np.asarray(self.coulomb_neg, float)
        level = np.where(v > 0, cp + (sp - cp) * g, -(cn + (sn - cn) * g))
        return -level - np.asarray(self.viscous, float) * v


def LoadFrictionConfig(arm: str, path: str | None = None) -> FrictionConfig:
    """Loads and validates friction parameters.

    Args:
        arm: A built-in arm or a profile's path; its profile's ``friction_file`` is the default.
        path: Optional YAML file that replaces the default.

    Raises:
        ConfigError: for a bad value, naming the field (and the file).
    """
    if path is None:
        default = LoadArm(arm).friction_file
        name = f"{default.parent.name}/{default.name}"
        cfg = yaml_load_typed(schema=FrictionConfig, filename=str(default))
    else:
        name = path
        try:
            cfg = yaml_load_typed(schema=FrictionConfig, filename=path)
        except Exception as e:  # the loader's own message names the key
            raise ConfigError(f"{path}: {e}") from None
    try:
        cfg.validate()
    except ConfigError as e:
        raise ConfigError(f"{name}: {e}") from None
    return cfg


@TemplateSystem.define("FrictionAnchor_", T_list=[float, AutoDiffXd])
def FrictionAnchor_(T):
    class Impl(LeafSystem_[T]):
        """Moves each joint's stick anchor while its friction actuator slides.

        Input ports:
            joint_state: [q (6), v (6)] of the arm joints [rad, rad/s].
            friction_effort: Actual effort of the six friction actuators [N·m] (the plant's
                net actuation, friction part).

        Output ports:
            friction_desired_state: [q_anchor (6), 0 (6)] for the friction actuators'
                PD controllers [rad, rad/s] (a state output port: no Python per read).

        The explicit part (asymmetry bias plus Stribeck drop) is ``ExplicitFrictionTorque``.

        State: the anchors [rad], updated every ``period`` [s]; an initialization event
        sets them to the joint angles (a context that skips it, e.g. a linearization,
        sets them itself). A TemplateSystem, so it converts to AutoDiffXd.

        Examples:
            >>> from basesense.plants.friction import FrictionAnchor, LoadFrictionConfig
            >>> anchor = FrictionAnchor(LoadFrictionConfig("puma560"), period=4e-4)
        """

        def _construct(self, config: FrictionConfig, period: float, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._config = config
            self._period = float(period)
            self._limit, _ = config.limit_and_bias()
            self._kp = np.where(self._limit > 0, self._limit / config.presliding_displacement, 0.0)
            self._kp_safe = np.where(self._kp > 0, self._kp, 1.0)
            self._has_limit, self._threshold = self._limit > 0, self._limit * (1 - 1e-9)
            self._state_in = self.DeclareVectorInputPort("joint_state", 12)
            self._effort_in = self.DeclareVectorInputPort("friction_effort", 6)
            # [anchors (6), 0 (6)]: the desired state itself, so that its output port is Drake's (no Python).
            self._index = self.DeclareDiscreteState(12)
            self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
            self.DeclareStateOutputPort("friction_desired_state", self._index)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._config, other._period, converter)

        def _initialize(self, context, discrete_state) -> None:
            discrete_state.get_mutable_vector(self._index).set_value(
                np.concatenate([self._state_in.Eval(context)[:6], np.zeros(6)])
            )

        def _update(self, context, discrete_state) -> None:
            if T is float:  # the state is pre-set to the current anchors: write only when one slides
                u = self._effort_in.Eval(context)
                sliding = self._has_limit & (np.abs(u) >= self._threshold)
                if sliding.any():
                    a = context.get_discrete_state(self._index).get_value()[:6]
                    q = self._state_in.Eval(context)[:6]
                    discrete_state.get_mutable_vector(self._index).SetFromVector(
                        np.concatenate([np.where(sliding, q + u / self._kp_safe, a), np.zeros(6)])
                    )
                return
            a = context.get_discrete_state(self._index).CopyToVector()[:6]
            q = self._state_in.Eval(context)[:6]
            u = self._effort_in.Eval(context)
            new = [
                q[i] + u[i] / self._kp[i] if self._limit[i] > 0 and abs(u[i]) >= self._limit[i] * (1 - 1e-9) else a[i]
                for i in range(6)
            ]
            discrete_state.get_mutable_vector(self._index).set_value(np.array(new + [T(0.0)] * 6))

        def effort_limit(self) -> np.ndarray:
            """The friction actuators' effort limits e [N·m]: the stick holds up to e, and slides at it."""
            return self._limit.copy()

        def friction_gains(self) -> tuple[np.ndarray, np.ndarray]:
            """(kp [N·m/rad], kd [N·m·s/rad]) of the friction actuators."""
            return self._kp, self._kp * self._config.stick_damping_time

    return Impl


FrictionAnchor = FrictionAnchor_[None]


def ExplicitFrictionTorque(config: FrictionConfig) -> SymbolicVectorSystem:
    """``FrictionConfig.explicit_torque`` as a Drake system evaluated in C++ (a symbolic expression; no
    Python per plant step; converts to AutoDiffXd).

    Input port: joint_state [q (6), v (6)], [rad, rad/s]. Output port: the explicit torque per joint [N·m].

    Examples:
        >>> import numpy as np
        >>> from basesense.plants.friction import ExplicitFrictionTorque, LoadFrictionConfig
        >>> cfg = LoadFrictionConfig("puma560")
        >>> system = ExplicitFrictionTorque(cfg)
        >>> ctx = system.CreateDefaultContext()
        >>> x = np.r_[np.zeros(6), 0.01, -0.02, 0.0, 1e-3, -1e-4, 0.5]
        >>> _ = system.get_input_port().FixValue(ctx, x)
        >>> bool(np.allclose(system.get_output_port().Eval(ctx), cfg.explicit_torque(x[6:]), rtol=1e-15))
        True
    """
    _, c = config.limit_and_bias()
    vs = np.asarray(config.stribeck_velocity, float)
    drop_pos = np.asarray(config.breakaway_pos, float) - np.asarray(config.coulomb_pos, float)
    drop_neg = -(np.asarray(config.breakaway_neg, float) - np.asarray(config.coulomb_neg, float))
    x = MakeVectorVariable(12, "joint_state")
    v = x[6:]
    torque = [
        float(c[i])
        + if_then_else(v[i] >= 0, float(drop_pos[i]), float(drop_neg[i])) * (1.0 - exp(-((v[i] / float(vs[i])) ** 2)))
        for i in range(6)
    ]
    return SymbolicVectorSystem(input=x, output=torque)
