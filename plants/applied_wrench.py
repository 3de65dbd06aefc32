"""A known wrench applied to a body from a given time: the test load of estimation experiments.

The iCub and Gattringer papers check their estimates against a known external wrench on the
end effector. ``StepWrench`` is that load for the plant's ``applied_spatial_force`` input: the
wrench F_Bq_W ([τ (N·m); f (N)], Drake order, at the point Bq of body B, expressed in W), zero
before ``t_on`` [s] and constant from it. ``AddStepWrenchOnTcp`` applies it at a station's TCP.
``WrenchOnBody`` applies whatever wrench its input port carries (a hand pushing the arm, from a
``TrajectorySource``).

Examples:
    >>> from pydrake.systems.framework import DiagramBuilder
    >>> from basesense.plants.station import MakeStation, StationConfig
    >>> from basesense.plants.applied_wrench import AddStepWrenchOnTcp
    >>> station = MakeStation(StationConfig(arm="tx90l", mount="six_axis"))
    >>> b = DiagramBuilder()
    >>> sd = b.AddNamedSystem("station", station.diagram)
    >>> load = AddStepWrenchOnTcp(b, sd, station, F_W=[0, 0, 0, 30.0, 0, -40.0], t_on=0.3)
    >>> load.GetOutputPort("spatial_forces").get_name()
    'spatial_forces'
"""

from collections.abc import Sequence

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem

from basesense.plants.station import Station
from basesense.plants.validation import check_scalar, check_vector


class StepWrench(LeafSystem):
    """A wrench on a body point from ``t_on``; see the module docstring.

    Args:
        body_index: The plant BodyIndex of B.
        p_BoBq_B: The point Bq in B [m] (3).
        F_W: The wrench [τ (N·m, 3); f (N, 3)] at Bq, expressed in W.
        t_on: When it starts [s].

    Output ports:
        spatial_forces: ExternallyAppliedSpatialForce list for the plant (abstract).
    """

    def __init__(self, body_index, p_BoBq_B, F_W, t_on: float):
        super().__init__()
        check_vector("F_W", F_W, size=6)
        check_vector("p_BoBq_B", p_BoBq_B, size=3)
        check_scalar("t_on", t_on, nonnegative=True)
        self._args = (body_index, np.asarray(p_BoBq_B, float), np.asarray(F_W, float), float(t_on))
        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]), self._calc
        )

    def _calc(self, context, output) -> None:
        body, p, F, t_on = self._args
        f = ExternallyAppliedSpatialForce()
        f.body_index, f.p_BoBq_B = body, p
        on = context.get_time() >= t_on
        f.F_Bq_W = SpatialForce(F[:3] * on, F[3:] * on)
        output.set_value([f])


class WrenchOnBody(LeafSystem):
    """The wrench on its input port applied at a body point: F_Bq_W [τ (N·m, 3); f (N, 3)] at Bq, in W.

    Args:
        body_index: The plant BodyIndex of B.
        p_BoBq_B: The point Bq in B [m] (3).

    Input ports:
        F_W: The wrench [τ (N·m); f (N)] at Bq, expressed in W (6).

    Output ports:
        spatial_forces: ExternallyAppliedSpatialForce list for the plant (abstract).

    Examples:
        >>> from pydrake.multibody.tree import BodyIndex
        >>> from basesense.plants.applied_wrench import WrenchOnBody
        >>> WrenchOnBody(BodyIndex(1), [0.0, 0.0, 0.1]).GetInputPort("F_W").size()
        6
    """

    def __init__(self, body_index, p_BoBq_B):
        super().__init__()
        self._body, self._p = body_index, check_vector("p_BoBq_B", p_BoBq_B, size=3)
        self._F = self.DeclareVectorInputPort("F_W", 6)
        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]), self._calc
        )

    def _calc(self, context, output) -> None:
        F = self._F.Eval(context)
        f = ExternallyAppliedSpatialForce()
        f.body_index, f.p_BoBq_B = self._body, self._p
        f.F_Bq_W = SpatialForce(F[:3], F[3:])
        output.set_value([f])


def AddStepWrenchOnTcp(
    builder: DiagramBuilder, station_system: Diagram, station: Station, *, F_W: Sequence[float], t_on: float
) -> StepWrench:
    """Adds a ``StepWrench`` named "tcp_load" at the station's TCP and connects it to ``applied_spatial_force``.

    Args:
        builder: The DiagramBuilder holding the station.
        station_system: The station's diagram inside ``builder``.
        station: The ``Station`` (its ``tcp_frame``).
        F_W: The wrench at the TCP [τ (N·m, 3); f (N, 3)], expressed in W.
        t_on: When it starts [s].
    """
    frame = station.tcp_frame
    load = builder.AddNamedSystem(
        "tcp_load", StepWrench(frame.body().index(), frame.GetFixedPoseInBodyFrame().translation(), F_W, t_on)
    )
    builder.Connect(load.get_output_port(), station_system.GetInputPort("applied_spatial_force"))
    return load
