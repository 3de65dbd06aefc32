"""Joint torque sensors beside an F/T sensor: their calibration and the fallback when one fails (iCub §III-B, §II-D).

The iCub paper calibrates each joint torque sensor against the joint torques its F/T sensor gives
(``systems/chain_sensor_estimator.py``): over a set of poses and loads, the sensor's reading s_j and the F/T
estimate τ̂_j are fitted by least squares as s_j = g_j τ̂_j + o_j (gain g_j [-], offset o_j [N·m]); the
calibrated sensor then reads (s_j - o_j) / g_j. When a joint sensor fails, that joint's torque is the
F/T-based estimate instead (§II-D); when the F/T sensor fails, the calibrated joint sensors stand alone.

Examples:
    >>> import numpy as np
    >>> from basesense.systems.joint_torque_sensors import CalibrateJointTorqueSensors
    >>> tau = np.random.default_rng(0).normal(0.0, 10.0, (50, 4))
    >>> cal = CalibrateJointTorqueSensors(1.02 * tau + 0.3, tau)
    >>> np.round(cal.gains, 6).tolist(), np.round(cal.offsets, 6).tolist()
    ([1.02, 1.02, 1.02, 1.02], [0.3, 0.3, 0.3, 0.3])
"""

from dataclasses import dataclass

import numpy as np


@dataclass
class JointTorqueSensorCalibration:
    """Per joint: ``gains`` [-], ``offsets`` [N·m] of s = g τ + o, and the fit's ``rms_residual`` [N·m]."""

    gains: np.ndarray
    offsets: np.ndarray
    rms_residual: np.ndarray

    def apply(self, readings) -> np.ndarray:
        """Calibrated torques (s - o) / g [N·m] of raw ``readings`` (N x n or n)."""
        return (np.asarray(readings, float) - self.offsets) / self.gains


def CalibrateJointTorqueSensors(readings, reference) -> JointTorqueSensorCalibration:
    """Least squares s_j = g_j τ̂_j + o_j per joint, over N samples.

    Args:
        readings: The joint torque sensors' raw readings s [N·m] (N x n).
        reference: The F/T-based joint torques τ̂ at the same instants [N·m] (N x n).

    Raises:
        ValueError: shapes that differ, fewer than two samples, non-finite data, or a joint whose reference
            does not vary (its gain and offset cannot be told apart).
    """
    s, r = np.atleast_2d(np.asarray(readings, float)), np.atleast_2d(np.asarray(reference, float))
    if s.shape != r.shape or s.shape[0] < 2:
        raise ValueError(
            f"CalibrateJointTorqueSensors: readings {s.shape} and reference {r.shape} need the "
            "same shape, two samples or more"
        )
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(r))):
        raise ValueError("CalibrateJointTorqueSensors: the data must be finite (drop the samples of a failed sensor)")
    gains, offsets, rms = (np.empty(s.shape[1]) for _ in range(3))
    for j in range(s.shape[1]):
        if np.ptp(r[:, j]) <= 1e-9 * max(1.0, np.max(np.abs(r[:, j]))):
            raise ValueError(
                f"CalibrateJointTorqueSensors: joint {j + 1}'s reference torque does not vary; "
                "add poses or loads that change it"
            )
        A = np.column_stack([r[:, j], np.ones(len(r))])
        (gains[j], offsets[j]), *_ = np.linalg.lstsq(A, s[:, j], rcond=None)
        rms[j] = np.sqrt(np.mean((A @ [gains[j], offsets[j]] - s[:, j]) ** 2))
    return JointTorqueSensorCalibration(gains, offsets, rms)


def FuseJointTorques(calibrated, sensor_valid, ft_estimate) -> np.ndarray:
    """The joint torques [N·m] (n): each calibrated joint sensor where it is valid, the F/T-based estimate where
    it has failed (§II-D). NaN only where both are missing."""
    tau = np.asarray(calibrated, float).copy()
    ok = np.asarray(sensor_valid, float) > 0.5
    ok &= np.isfinite(tau)
    tau[~ok] = np.asarray(ft_estimate, float)[~ok]
    return tau
