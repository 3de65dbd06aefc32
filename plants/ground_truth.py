"""Ground-truth readouts of the plant: base wrench, joint torques, mount sensors.

Everything here is read from what the plant itself computes (reaction forces of its
joints, its state), never from an estimator, so estimates can be tested against it.

Sign and frame conventions (CONVENTIONS.md):
- ``true_base_wrench``: the wrench the arm exerts on the sensor, at Bo, expressed in B,
  Drake order [τx τy τz fx fy fz] (at rest f_z = -m g). It is minus the reaction force
  of the weld between the sensor's top body and the arm's base link (F_CJc_Jc, on the
  arm's base at Bo, expressed in the base link frame, which coincides with B).
- ``true_sensor_wrench``: the wrench the sensor's top body exerts on its elastic
  elements, at Bo, in B: the base wrench plus the top body's own weight and inertia.
  This is what the sensing elements carry (cells, spokes, AMTI beams).
- ``true_joint_torque``: torque transmitted by each arm joint to its child link about the
  joint axis [N·m] (motor torque after friction and damping).

Examples:
    >>> # Built and wired by basesense.plants.station.MakeStation; see there.
"""

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce_
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from basesense.plants.compliant_mount import MountHandles


@TemplateSystem.define("GroundTruth_", T_list=[float, AutoDiffXd])
def GroundTruth_(T):
    class Impl(LeafSystem_[T]):
        """Exports true base wrench, joint torques and the mount's sensing-element loads.

        Input ports:
            reaction_forces: The plant's reaction forces (abstract, one SpatialForce per joint).
            plant_state: The plant's full state [q; v].

        Output ports:
            true_base_wrench: F_Bo_B, arm on sensor, [τ (N·m); f (N)] (6).
            true_sensor_wrench: Top body on elastic elements at Bo, in B (6). Absent for the
                ideal mount (where it equals the base wrench plus nothing: no top body mass).
            true_joint_torque: Per arm joint, about its axis [N·m] (6).
            mount_deflection: Mount joint positions (x, y, z [m], rx, ry, rz [rad]) (6).
            The mount's sensing elements, its config's ``sensing_outputs()`` (``plants/mounts.py``): e.g.
            true_cell_forces (load cells: per cell [f_w (compression), f_tx, f_ty], [N] (9)) or
            true_gauge_strains (spoke plate: eight surface strains [-], spoke 1 top, spoke 1 bottom, ...).
        """

        def _construct(
            self,
            plant,
            arm_joints,
            base_weld,
            mount: MountHandles | None,
            mount_config=None,
            chain_weld=None,
            converter=None,
        ):
            LeafSystem_[T].__init__(self, converter)
            self._ctor_args = (plant, arm_joints, base_weld, mount, mount_config, chain_weld)
            self._chain_index = None if chain_weld is None else int(chain_weld.index())
            self._arm_joint_indices = [int(j.index()) for j in arm_joints]
            self._axes = [np.asarray(j.revolute_axis()) for j in arm_joints]
            self._weld_index = int(base_weld.index())
            self._mount = mount
            self._config = mount_config
            self._reactions = self.DeclareAbstractInputPort(
                "reaction_forces", AbstractValue.Make([SpatialForce_[T]()] * plant.num_joints())
            )
            self._state = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
            self._nq = plant.num_positions()
            self._mount_q = [j.position_start() for j in mount.joints] if mount is not None else []
            self.DeclareVectorOutputPort("true_base_wrench", 6, self._calc_base)
            self.DeclareVectorOutputPort("true_joint_torque", 6, self._calc_joint_torque)
            if chain_weld is not None:
                self.DeclareVectorOutputPort("true_chain_sensor_wrench", 6, self._calc_chain)
            if mount is not None:
                self.DeclareVectorOutputPort("true_sensor_wrench", 6, self._calc_sensor)
                self.DeclareVectorOutputPort("mount_deflection", 6, self._calc_deflection)
            if mount is not None:  # each a linear map of the elastic wrench or of the deflection, once
                for name, (basis, matrix) in mount_config.sensing_outputs().items():
                    calc = self._calc_from_wrench if basis == "elastic_wrench" else self._calc_from_deflection
                    self.DeclareVectorOutputPort(
                        name, matrix.shape[0], lambda context, output, M=matrix, f=calc: f(context, output, M)
                    )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, *other._ctor_args, converter=converter)

        def _calc_base(self, context, output: BasicVector_[T]) -> None:
            F = self._reactions.Eval(context)[self._weld_index]
            output.SetFromVector(-F.get_coeffs())

        def _calc_chain(self, context, output: BasicVector_[T]) -> None:
            # F on the child (link k) at link k's origin, in link k: the proximal side's wrench on the distal chain.
            output.SetFromVector(self._reactions.Eval(context)[self._chain_index].get_coeffs())

        def _calc_joint_torque(self, context, output: BasicVector_[T]) -> None:
            reactions = self._reactions.Eval(context)
            tau = [reactions[i].rotational() @ a for i, a in zip(self._arm_joint_indices, self._axes, strict=True)]
            output.SetFromVector(np.array(tau))

        def _elastic_on_top_C(self, context) -> SpatialForce_[T]:
            return self._reactions.Eval(context)[int(self._mount.joints[-1].index())]

        def _calc_sensor(self, context, output: BasicVector_[T]) -> None:
            # Reaction on T at Co, in C (C is parallel to B); the sensing elements feel the
            # opposite, shifted from Co to Bo.
            F_TCo = self._elastic_on_top_C(context)
            F_Bo = F_TCo.Shift(-self._mount.p_BoCo_B)
            output.SetFromVector(-F_Bo.get_coeffs())

        def _calc_deflection(self, context, output: BasicVector_[T]) -> None:
            x = self._state.Eval(context)
            output.SetFromVector(np.array([x[i] for i in self._mount_q]))

        def _calc_from_wrench(self, context, output: BasicVector_[T], matrix: np.ndarray) -> None:
            output.SetFromVector(matrix @ self._elastic_on_top_C(context).get_coeffs())

        def _calc_from_deflection(self, context, output: BasicVector_[T], matrix: np.ndarray) -> None:
            x = self._state.Eval(context)
            twist = np.array([x[i] for i in self._mount_q])
            output.SetFromVector(matrix @ twist)

    return Impl


GroundTruth = GroundTruth_[None]
