"""Test helper: the TX90L locked on the ideal sensor, with a known wrench applied at its TCP."""

import numpy as np
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.analysis import Simulator

from basesense.plants.station import MakeStation, StationConfig

Q0 = np.array([0.3, 0.5, 0.4, 0.2, 0.6, 0.1])


class LockedArm:
    """``apply(F)`` puts F_E_W [τ; f] at the TCP and steps 10 ms; ``port(name)`` reads a station output."""

    def __init__(self, chain_sensor_link: int = 0, q0=Q0):
        self.station = MakeStation(
            StationConfig(
                arm="tx90l",
                mount="ideal",
                friction_enabled=False,
                q0=[float(v) for v in q0],
                chain_sensor_link=chain_sensor_link,
            )
        )
        self.sim = Simulator(self.station.diagram)
        ctx = self.sim.get_mutable_context()
        self.station.diagram.GetInputPort("motor_torque_command").FixValue(ctx, np.zeros(6))
        self.station.SetInitialState(ctx)
        self.plant_context = self.station.plant.GetMyMutableContextFromRoot(ctx)
        for joint in self.station.arm_joints:
            joint.Lock(self.plant_context)

    def apply(self, F_E_W) -> None:
        F = np.asarray(F_E_W, float)
        force = ExternallyAppliedSpatialForce()
        force.body_index = self.station.tcp_frame.body().index()
        force.p_BoBq_B = self.station.tcp_frame.GetFixedPoseInBodyFrame().translation()
        force.F_Bq_W = SpatialForce(F[:3], F[3:])
        self.station.diagram.GetInputPort("applied_spatial_force").FixValue(self.sim.get_mutable_context(), [force])
        self.sim.AdvanceTo(self.sim.get_context().get_time() + 0.01)

    def port(self, name: str) -> np.ndarray:
        d = self.station.diagram
        return d.GetOutputPort(name).Eval(d.GetMyContextFromRoot(self.sim.get_context())).copy()

    def p_WTcp(self) -> np.ndarray:
        plant, frame = self.station.plant, self.station.tcp_frame
        return plant.CalcRelativeTransform(self.plant_context, plant.world_frame(), frame).translation()
