"""Joint drives: motor torque command -> joint torque through the gear, with readouts.

Per joint i: τ_joint = G_i · τ_motor, with the motor torque clamped at the joint effort
limit divided by |G_i| (Drake would clamp silently; here the clamp is explicit and
flagged). The measured motor torque is the applied motor torque plus white noise of
standard deviation ``motor_torque_noise`` (the base sensor's calibration, Gattringer §4, uses it, as
Gattringer et al. 2021 eq. (15) uses the joint-2 motor torque), sampled and held at the
drive period with a seeded generator: the same seed gives the same numbers.

Examples:
    >>> import numpy as np
    >>> from basesense.plants.drive import Drive, DriveConfig
    >>> drive = Drive(DriveConfig(), gear_ratio=np.full(6, 100.0),
    ...               effort_limit=np.full(6, 50.0), period=4e-4)
"""

from dataclasses import dataclass

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from basesense.plants.validation import check_scalar


@dataclass
class DriveConfig:
    """Drive electronics.

    Attributes:
        motor_torque_noise: Std of the measured motor torque noise, motor side [N·m].
        seed: Seed of the noise generator.
    """

    motor_torque_noise: float = 0.0
    seed: int = 0

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        check_scalar("drive.motor_torque_noise", self.motor_torque_noise, nonnegative=True)
        check_scalar("drive.seed", self.seed, nonnegative=True)


def SaturationFlags(excess: np.ndarray) -> np.ndarray:
    """1.0 where the drive clamped, else 0.0, from a log of the station's ``saturation_excess`` [N·m]
    (command minus applied motor torque: exactly zero inside the limits)."""
    return (np.abs(np.asarray(excess, float)) > 0.0).astype(float)


@TemplateSystem.define("Drive_", T_list=[float, AutoDiffXd])
def Drive_(T):
    class Impl(LeafSystem_[T]):
        """Six motor drives with gear ratio, torque saturation and a motor torque readout.

        Input ports:
            motor_torque_command: Commanded motor torque, motor side [N·m] (6).

        Output ports:
            joint_torque: Torque applied to the joint, joint side [N·m] (6); goes to the
                plant's motor actuators.
            measured_motor_torque: Applied motor torque plus noise, motor side [N·m] (6),
                noise sampled at ``period`` (``period = 0``: a continuous drive, no noise).
            saturated: 1.0 where the command exceeded the limit and was clamped, else 0.0.

        A TemplateSystem, so a loop through it converts to AutoDiffXd (the noise is a
        state, constant under differentiation).

        Examples:
            >>> import numpy as np
            >>> from basesense.plants.drive import Drive, DriveConfig
            >>> d = Drive(DriveConfig(motor_torque_noise=0.01, seed=3), np.full(6, 50.0),
            ...           np.full(6, 100.0), period=4e-4)
        """

        def _construct(self, config: DriveConfig, gear_ratio, effort_limit, period: float, converter=None):
            LeafSystem_[T].__init__(self, converter)
            config.validate()
            self._config = config
            self._period = float(period)
            self._G = np.asarray(gear_ratio, dtype=float)
            self._effort = np.asarray(effort_limit, dtype=float)
            if self._G.shape != (6,) or not np.all(np.isfinite(self._G) & (self._G != 0)):
                raise ValueError(f"Drive: gear_ratio needs 6 finite, non-zero entries, got {self._G.tolist()}")
            if self._effort.shape != (6,) or not np.all(self._effort > 0):
                raise ValueError(f"Drive: effort_limit needs 6 entries > 0 [N·m], got {self._effort.tolist()}")
            if not self._period >= 0:
                raise ValueError(f"Drive: period must be >= 0 [s], got {period}")
            self._motor_limit = self._effort / np.abs(self._G)
            self._sigma = config.motor_torque_noise
            self._seed = int(config.seed)
            self._rng = np.random.default_rng(self._seed)
            self._cmd = self.DeclareVectorInputPort("motor_torque_command", 6)
            self._noise = None
            if self._period > 0 and self._sigma > 0:
                self._noise = self.DeclareDiscreteState(6)
                self.DeclareInitializationDiscreteUpdateEvent(self._reseed)
                self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._draw)
            elif self._sigma > 0:
                raise ValueError("drive.motor_torque_noise: a continuous drive (period 0) has no sampled noise")
            self.DeclareVectorOutputPort("joint_torque", 6, self._calc_joint)
            self.DeclareVectorOutputPort("measured_motor_torque", 6, self._calc_measured)
            self.DeclareVectorOutputPort("saturated", 6, self._calc_saturated)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._config, other._G, other._effort, other._period, converter)

        def _reseed(self, context, state) -> None:
            self._rng = np.random.default_rng(self._seed)
            self._draw(context, state)

        def _draw(self, context, state) -> None:
            noise = self._sigma * self._rng.standard_normal(6) if self._sigma > 0 else np.zeros(6)
            state.get_mutable_vector(self._noise).set_value(noise)

        def _applied_motor_torque(self, context) -> np.ndarray:
            cmd = self._cmd.Eval(context)
            if T is float:
                return np.clip(cmd, -self._motor_limit, self._motor_limit)
            return np.array(
                [c if -m <= c <= m else T(m if c > 0 else -m) for c, m in zip(cmd, self._motor_limit, strict=True)]
            )

        def _calc_joint(self, context, output: BasicVector_[T]) -> None:
            output.SetFromVector(self._G * self._applied_motor_torque(context))

        def _calc_measured(self, context, output: BasicVector_[T]) -> None:
            tau = self._applied_motor_torque(context)
            if self._noise is not None:
                tau = tau + context.get_discrete_state(self._noise).CopyToVector()
            output.SetFromVector(tau)

        def _calc_saturated(self, context, output: BasicVector_[T]) -> None:
            cmd = self._cmd.Eval(context)
            if T is float:
                output.SetFromVector((np.abs(cmd) > self._motor_limit).astype(float))
                return
            output.SetFromVector(
                np.array([T(1.0 if abs(c) > m else 0.0) for c, m in zip(cmd, self._motor_limit, strict=True)])
            )

        def motor_limit(self) -> np.ndarray:
            """Motor-side torque limits [N·m]."""
            return self._motor_limit.copy()

    return Impl


Drive = Drive_[None]
