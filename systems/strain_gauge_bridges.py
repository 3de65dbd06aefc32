"""Joint torque sensing through strain-gauge half-bridges on sensorised parts (iCub paper §II-B, eqs. 4, 5, 7, 8).

A joint torque sensor of the iCub arm is one or two half Wheatstone bridges, each a couple of semiconductor gauges
glued on a part of the transmission and read by its own ADC channel. A part may carry a combination of joint
torques: the shoulder pitch's gauges sit on motor 0's shaft, ahead of the cable-coupled shoulder, and by the first
row of eq. (4), τ_m0 = τ_pitch + τ_roll. So the layout is:

- ``parts`` (p x n): each sensorised part's torque as a combination of the n sensed joints' torques, the coupling
  matrix's rows (the identity where every part sits on its joint, after the transmission);
- ``channels``: each half-bridge's part and the share of that part's torque it reads (two bridges on one part,
  e.g. the roll pulley's two beams: a half each).

A calibrated channel reads its share of its part's torque; a part's torque is the sum of its channels (eqs. 5, 7);
the joints' torques solve ``parts`` τ = the parts' torques, which for the shoulder pitch is eq. (8): the shaft's
channels less the roll's calibrated torque. That subtraction puts the roll sensor's noise into the pitch: with
equal channels σ_pitch = √2 σ_roll (the paper's Fig. 8: 0.186 against 0.131 N·m).

Examples:
    >>> import numpy as np
    >>> from basesense.systems.strain_gauge_bridges import ICUB_SHOULDER_AND_ELBOW
    >>> tau = np.array([[2.0], [-0.5], [1.0]])  # pitch, roll, elbow [N·m]
    >>> reads = ICUB_SHOULDER_AND_ELBOW.channel_torques(tau)  # what each half-bridge's share carries
    >>> reads.ravel().tolist()
    [0.75, 0.75, -0.25, -0.25, 1.0]
    >>> ICUB_SHOULDER_AND_ELBOW.joint_torques(reads).ravel().tolist()  # eqs. 5, 7, 8
    [2.0, -0.5, 1.0]
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HalfBridge:
    """One half-bridge channel: the index of the part it is glued on, the share of that part's torque it reads
    [-], and its name (the paper's s_i)."""

    part: int
    share: float
    name: str


@dataclass(frozen=True)
class BridgeLayout:
    """Sensorised parts and their half-bridge channels (module docstring).

    Attributes:
        joints: The sensed joints' names, in the order of ``parts``' columns.
        parts: (p x n) each part's torque as a combination of the joints' torques [-]; square and invertible.
        part_names: A name per part.
        channels: The half-bridges; each part's shares sum to 1.
    """

    joints: tuple[str, ...]
    parts: tuple[tuple[float, ...], ...]
    part_names: tuple[str, ...]
    channels: tuple[HalfBridge, ...]

    def __post_init__(self) -> None:
        P = self.matrix()
        if P.shape != (len(self.joints), len(self.joints)) or len(self.part_names) != P.shape[0]:
            raise ValueError("BridgeLayout: parts must be square over the joints, with a name per part")
        if abs(np.linalg.det(P)) < 1e-12:
            raise ValueError("BridgeLayout: the parts' torques do not determine the joints' (singular parts)")
        for p in range(P.shape[0]):
            shares = sum(c.share for c in self.channels if c.part == p)
            if abs(shares - 1.0) > 1e-12:
                raise ValueError(f"BridgeLayout: the shares of part {self.part_names[p]} sum to {shares:g}, not 1")

    def matrix(self) -> np.ndarray:
        """``parts`` as an array (p x n)."""
        return np.asarray(self.parts, float)

    def channel_torques(self, tau) -> np.ndarray:
        """The torque each channel's share carries [N·m] (c x N) from the sensed joints' torques ``tau`` (n x N)."""
        parts = self.matrix() @ np.asarray(tau, float).reshape(len(self.joints), -1)
        return np.array([c.share * parts[c.part] for c in self.channels])

    def joint_torques(self, channels) -> np.ndarray:
        """The joints' torques [N·m] (n x N) from calibrated channel readings (c x N): each part the sum of its
        channels, then the coupling solved (eq. 8 for a part that carries two joints' torques)."""
        ch = np.asarray(channels, float).reshape(len(self.channels), -1)
        parts = np.zeros((len(self.part_names), ch.shape[1]))
        for c, row in zip(self.channels, ch, strict=True):
            parts[c.part] += row
        return np.linalg.solve(self.matrix(), parts)


#: The iCub arm's strain-gauged joints (iCub paper §II-B): the shoulder pitch's two half-bridges s4, s5 on motor 0's
#: hollow shaft, which carries τ_pitch + τ_roll (eq. 4's first row), read as eq. (8); the roll's s2, s3 on the two
#: beams of its pulley after the coupling, a half each, eq. (7); the elbow's one half-bridge s1 on its spokes,
#: eq. (5). The shoulder yaw has no gauges (its torque comes from the F/T sensor, eq. 6).
ICUB_SHOULDER_AND_ELBOW = BridgeLayout(
    joints=("shoulder pitch", "shoulder roll", "elbow"),
    parts=((1.0, 1.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    part_names=("motor 0 shaft", "roll pulley", "elbow spokes"),
    channels=(
        HalfBridge(0, 0.5, "s4"),
        HalfBridge(0, 0.5, "s5"),
        HalfBridge(1, 0.5, "s2"),
        HalfBridge(1, 0.5, "s3"),
        HalfBridge(2, 1.0, "s1"),
    ),
)
