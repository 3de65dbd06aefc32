"""The Titan II's structure as elastic joints: link and linkage compliance lumped at each joint.

The rigid Titan II model's lowest modes are its oil columns (``plants/hydraulic_actuator.py``: the link on the
held valve's oil spring, 8-12 Hz on joints 1-3). The real arm also bends: its links, the linkages between the
cylinders and the links, the pedestal. This module lumps that structure at each joint as the two-mass model of
``plants/elastic_joints.py``: the actuator side (the piston, its linkage and the link's root, inertia B) turns at
θ, which the joint's resolver reads (it sits at the joint, before the link's bending); the rest of the arm follows
at q through a torsional spring K and damper D. The actuator's flow and torque act on θ; the seals' friction stays
on the link side, q (the station's friction actuators; at the structure's frequencies the two sides move alike).

How the three numbers per joint are set, each [EST] (the Titan's structural stiffness is not published; a search
of the reference folder and the pages corpus found no natural frequency of a Titan arm):

- K: links are sized for the torque they carry, so each joint's structure deflects alike under its actuator's
  rated torque S = D P_s: K_i = S_i / φ. φ is set so that the TCP sags ``sag`` under the rated load at full
  horizontal extension, δ = W Σ_i J_z,i² / K_i (J_z,i the TCP's vertical lever about joint i there,
  ``TITAN2_EXTENDED_LEVER``). The rated load is the Titan 4's published 122 kg at full extension
  (``TITAN2_RATED_LOAD``, reference/parameters.md, a recollection); the sag 10 mm, 0.5 % of the 1.9 m reach
  (``TITAN2_RATED_SAG``): a lightweight (77 kg), strength-sized arm of this class. So φ = 2.9 mrad and joint 3's
  locked-actuator mode √(K/M_33) lies at 22 Hz at the reference pose, the shoulder's (joints 1-2) at 15-17 Hz:
  twice their oil columns.
- D = 2 ζ_s √(K M_ii) at the reference pose, ζ_s = 2 % (``TITAN2_STRUCTURAL_DAMPING``: bolted and welded metal
  structures give 1-5 %).
- B = β M_ii at the reference pose, β = 0.1 (``TITAN2_ACTUATOR_SHARE``: the piston, the linkage and the root of
  the link move with the actuator).

What it does to the loop: the resolver and the actuator sit on the actuator side, so the structure raises the P
loop's Kp limit on joint 3 rather than lowering it (the continuous model's K_v 9.69 1/s against the rigid arm's
7.98; sampled at the default plant step 10.13, first order in the step: 9.82 at half of it). The mode that goes
unstable is still the oil columns' (6.3 Hz), not the structure's 22 Hz. So the tracking tasks keep the rigid arm,
whose limit is the lower one; ``python -m tests.benchmarks.bench_titan2 --part sensitivities`` runs Table 2 with
the structure added, the rule's gains searched on it (docs/studies/titan2.md). Set it with
``HydraulicTracking(...).station.elastic_joints = Titan2Structure()``.

Units: m, N, N·m, rad, kg·m².

Examples:
    >>> from basesense.plants.titan2_structure import Titan2Structure
    >>> cfg = Titan2Structure()
    >>> cfg.enabled, round(cfg.stiffness[2] / 1e5, 2)  # joint 3's spring [1e5 N·m/rad]
    (True, 2.14)
"""

import numpy as np
from pydrake.multibody.tree import UniformGravityFieldElement

from basesense.plants.elastic_joints import ElasticJointConfig
from basesense.plants.hydraulic_actuator import TITAN2_REFERENCE_INERTIA, Titan2Hydraulics
from basesense.plants.validation import check_scalar

#: The rated load at full extension [N], [EST]: the Titan 4's 122 kg (reference/parameters.md, a recollection of
#: the Schilling datasheet).
TITAN2_RATED_LOAD = 122.0 * UniformGravityFieldElement.kDefaultStrength  # the plant's gravity [m/s²]
#: The TCP's sag under the rated load at full horizontal extension [m], [EST]: 0.5 % of the 1.9 m reach.
TITAN2_RATED_SAG = 0.010
#: Damping ratio of each joint's structural mode with its actuator locked [-], [EST]: bolted metal, 1-5 %.
TITAN2_STRUCTURAL_DAMPING = 0.02
#: The actuator side's share of each joint's inertia M_ii at the reference pose [-], [EST].
TITAN2_ACTUATOR_SHARE = 0.1
#: The TCP's vertical lever about each joint at full horizontal extension (q = 0) [m], [DER: the Titan II URDF's
#: translational Jacobian; a test recomputes it].
TITAN2_EXTENDED_LEVER = np.array([0.0, 1.45, 0.8, 0.15, 0.0, 0.0])


def Titan2StructureStiffness(sag: float = TITAN2_RATED_SAG) -> np.ndarray:
    """K per joint [N·m/rad]: S_i / φ with φ such that the rated load sags the extended TCP by ``sag`` [m]."""
    check_scalar("sag", sag, positive=True)
    S = Titan2Hydraulics().torque_limit()
    phi = sag / (TITAN2_RATED_LOAD * np.sum(TITAN2_EXTENDED_LEVER**2 / S))
    return S / phi


def Titan2Structure(
    sag: float = TITAN2_RATED_SAG,
    damping_ratio: float = TITAN2_STRUCTURAL_DAMPING,
    actuator_share: float = TITAN2_ACTUATOR_SHARE,
) -> ElasticJointConfig:
    """The Titan II's structure as ``StationConfig.elastic_joints`` (module docstring): the rated load's TCP sag
    ``sag`` [m], the locked-actuator modes' ``damping_ratio`` [-] and the actuator side's ``actuator_share`` of M_ii
    [-] at the reference pose."""
    check_scalar("damping_ratio", damping_ratio, nonnegative=True)
    check_scalar("actuator_share", actuator_share, positive=True)
    K = Titan2StructureStiffness(sag)
    M = TITAN2_REFERENCE_INERTIA
    return ElasticJointConfig(
        enabled=True,
        stiffness=K.tolist(),
        damping=(2.0 * damping_ratio * np.sqrt(K * M)).tolist(),
        motor_inertia=(actuator_share * M).tolist(),
    )
