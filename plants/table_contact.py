"""A stiff table pressed by a point of the robot: an environment model for force control in contact.

Lange et al. press an industrial robot's tool on a compliant environment; their figures (KR16:
0.003 mm/N vertical, 0.030 mm/N lateral) are total compliances. Here the table carries the
whole of them: a unilateral spring on one point of a body (the TCP), applied to the plant
through its ``applied_spatial_force`` input and read back exactly as a stiff EE force sensor
would read it. ``AddTableContact`` wires it to a station in a builder.

Examples:
    >>> from pydrake.systems.framework import DiagramBuilder
    >>> from basesense.plants.station import MakeStation, StationConfig
    >>> from basesense.plants.table_contact import AddTableContact, TableContactConfig
    >>> station = MakeStation(StationConfig(arm="tx90l", mount="six_axis"))
    >>> b = DiagramBuilder()
    >>> sd = b.AddNamedSystem("station", station.diagram)
    >>> table = AddTableContact(b, sd, station.tcp_frame, config=TableContactConfig(height=0.3), period=4e-4)
    >>> table.GetOutputPort("force").size()
    3
"""

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.multibody.tree import Frame
from pydrake.systems.framework import BasicVector, Diagram, DiagramBuilder, LeafSystem

from basesense.plants.validation import check_scalar


@dataclass
class TableContactConfig:
    """The table.

    Attributes:
        height: Height of its top in W [m].
        compliance: Vertical compliance [m/N] (0.003 mm/N: the KR16's vertical figure, Lange et al.).
        lateral_compliance: Lateral compliance of the anchored contact [m/N] (0.030 mm/N, the KR16's).
    """

    height: float = 0.3
    compliance: float = 3e-6
    lateral_compliance: float = 3e-5

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        check_scalar("height", self.height)
        check_scalar("compliance", self.compliance, positive=True)
        check_scalar("lateral_compliance", self.lateral_compliance, positive=True)


class TableContact(LeafSystem):
    """A unilateral spring table on a body point: the wrench it applies (to the plant) and reads (the sensor).

    The table's top is the plane z = ``z_table`` of W. While the point Q is below it, the table
    pushes up with k_z · depth and holds Q laterally with k_xy · (anchor − p_xy), the anchor being
    where Q touched down (a sticking contact: the lateral spring stands for the table's and the
    tool's lateral compliance, not for friction). Above the plane the force is zero and the anchor
    is released. The anchor is discrete state updated every ``period`` [s] (the plant step), so a
    sampled linearization sees it.

    Args:
        body_index: The plant BodyIndex carrying Q.
        p_BQ: Q in that body's frame [m] (3).
        z_table: Height of the table's top in W [m].
        k_z, k_xy: Vertical and lateral stiffness [N/m].
        period: Update period of the anchor [s].

    Input ports:
        body_poses: The plant's body poses (abstract).

    Output ports:
        spatial_forces: ExternallyAppliedSpatialForce list for the plant (abstract).
        force: The table's force on the TCP [N] (3, W): up while pressed.
    """

    def __init__(self, body_index, p_BQ, z_table: float, k_z: float, k_xy: float, period: float):
        super().__init__()
        self._index, self._p = body_index, np.asarray(p_BQ, float)
        self._z, self._kz, self._kxy = float(z_table), float(k_z), float(k_xy)
        self._poses = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        self._anchor = self.DeclareDiscreteState(BasicVector([0.0, 0.0, 0.0]))  # [x, y, touching]
        # The touch-down anchor, updated every plant step (periodic, so the sampled linearization sees it).
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]), self._calc_spatial
        )
        self._force = self.DeclareVectorOutputPort("force", 3, self._calc_force)

    def _point(self, context) -> np.ndarray:
        return self._poses.Eval(context)[int(self._index)] @ self._p

    def Force(self, context) -> np.ndarray:
        """The table's force on the point [N] (W)."""
        p = self._point(context)
        a = context.get_discrete_state(self._anchor).get_value()
        depth = self._z - p[2]
        if depth <= 0:
            return np.zeros(3)
        anchor = a[:2] if a[2] > 0.5 else p[:2]
        return np.r_[-self._kxy * (p[:2] - anchor), self._kz * depth]

    def _update(self, context, discrete_state) -> None:
        p = self._point(context)
        a = context.get_discrete_state(self._anchor).get_value()
        if p[2] < self._z:
            new = a if a[2] > 0.5 else np.r_[p[:2], 1.0]
        else:
            new = np.zeros(3)
        discrete_state.get_mutable_vector(self._anchor).SetFromVector(new)

    def _calc_force(self, context, output) -> None:
        output.SetFromVector(self.Force(context))

    def _calc_spatial(self, context, output) -> None:
        f = ExternallyAppliedSpatialForce()
        f.body_index, f.p_BoBq_B = self._index, self._p
        f.F_Bq_W = SpatialForce(np.zeros(3), self._force.Eval(context))  # the cached force, computed once
        output.set_value([f])


def AddTableContact(
    builder: DiagramBuilder, station_system: Diagram, frame: Frame, *, config: TableContactConfig, period: float
) -> TableContact:
    """Adds a ``TableContact`` named "table" under ``frame``'s origin and wires it to the station.

    Args:
        builder: The DiagramBuilder holding the station.
        station_system: The station's diagram inside ``builder`` (ports ``body_poses``,
            ``applied_spatial_force``).
        frame: The plant frame whose origin presses on the table (the station's ``tcp_frame``).
        config: The table; validated here.
        period: The plant's time step [s] (the anchor's update period).

    Returns:
        The system; its ``force`` output is the table's force on the point [N] (3, W).
    """
    config.validate()
    check_scalar("period", period, positive=True)
    X_BQ = frame.GetFixedPoseInBodyFrame()
    table = builder.AddNamedSystem(
        "table",
        TableContact(
            frame.body().index(),
            X_BQ.translation(),
            config.height,
            1.0 / config.compliance,
            1.0 / config.lateral_compliance,
            period,
        ),
    )
    builder.Connect(station_system.GetOutputPort("body_poses"), table.GetInputPort("body_poses"))
    builder.Connect(table.GetOutputPort("spatial_forces"), station_system.GetInputPort("applied_spatial_force"))
    return table
