"""Evidence for the contact representation of the tool change (issue 7, item 1).

A tool pushed sideways into the bore wall, and pushed down onto the opening on a vertical rail,
must see forces of the right direction and size: at equilibrium the holder's wrench on the tool
balances the applied load, and on the opening its direction is the surface normal there.
"""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import AddMultibodyPlant, ExternallyAppliedSpatialForce, MultibodyPlantConfig
from pydrake.multibody.tree import FixedOffsetFrame, PrismaticJoint
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource

from basesense.plants.toolholder import (
    AddTool,
    AddToolholder,
    ContactWrenchOnTool,
    HolderProfile,
    ToolBandCentres,
    ToolholderConfig,  # fmt: skip
)
from basesense.plants.validation import ConfigError


def _world(config, force_W, rail_x=None, contact_model="hydroelastic", p_ToQ=(0.0, 0.0, 0.0)):
    b = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=4e-4, discrete_contact_approximation="sap",
                                                      contact_model=contact_model), b)  # fmt: skip
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    AddToolholder(plant, config, RigidTransform())
    tool = AddTool(plant, config)
    joint = None
    if rail_x is not None:
        rail = plant.AddFrame(FixedOffsetFrame("rail", plant.world_frame(), RigidTransform([rail_x, 0.0, 0.0])))
        joint = plant.AddJoint(PrismaticJoint("rail_z", rail, tool.body_frame(), [0.0, 0.0, 1.0]))
    plant.Finalize()
    f = ExternallyAppliedSpatialForce()
    f.body_index, f.p_BoBq_B, f.F_Bq_W = tool.index(), np.asarray(p_ToQ), SpatialForce(np.zeros(3), np.asarray(force_W))
    src = b.AddSystem(ConstantValueSource(AbstractValue.Make([f])))
    b.Connect(src.get_output_port(), plant.get_applied_spatial_force_input_port())
    diagram = b.Build()
    sim = Simulator(diagram)
    return sim, plant, tool, joint


def test_side_push_into_the_bore_wall_is_resisted_horizontally_by_the_load():
    cfg = ToolholderConfig(friction=0.0)
    # Pushed midway between its two bands, so that it translates without tilting.
    sim, plant, tool, _ = _world(cfg, [50.0, 0.0, 0.0], p_ToQ=(0.0, 0.0, float(np.mean(ToolBandCentres(cfg)))))
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    z = -cfg.bore_depth + cfg.tool_length / 2 + 1e-3  # 1 mm above the seat, inside the bore
    plant.SetFreeBodyPose(ctx, tool, RigidTransform([0.0, 0.0, z]))
    sim.AdvanceTo(0.3)
    F = ContactWrenchOnTool(plant, ctx, tool)
    np.testing.assert_allclose(F.translational(), [-50.0, 0.0, 0.0], atol=0.5)
    x = tool.EvalPoseInWorld(ctx).translation()[0]
    # At the wall: the clearance, plus the tool polygon's inset (~ r(1 - cos(hint / 2r))), plus < 10 µm sinking.
    inset = cfg.tool_radius * (1 - np.cos(cfg.resolution_hint / (2 * cfg.tool_radius)))
    assert cfg.clearance <= x < cfg.clearance + 2 * inset + 1e-5


@pytest.mark.parametrize("opening", ["radius", "cone"])
def test_pressing_down_on_the_opening_pushes_the_tool_towards_the_axis_along_the_normal(opening):
    # The tool on a vertical rail at the lateral offset where its rim meets the opening's 45° point.
    cfg = ToolholderConfig(friction=0.0, opening=opening)
    rb, rc = cfg.bore_radius(), cfg.chamfer_radius
    r45 = rb + rc - rc * np.cos(np.pi / 4) if opening == "radius" else rb + rc / 2
    z45 = -rc + rc * np.sin(np.pi / 4) if opening == "radius" else -rc / 2
    offset = r45 - cfg.tool_radius
    sim, plant, tool, joint = _world(cfg, [0.0, 0.0, -50.0], rail_x=offset)
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    joint.set_translation(ctx, z45 + cfg.tool_length / 2 + 5e-5)
    sim.AdvanceTo(0.4)
    f = ContactWrenchOnTool(plant, ctx, tool).translational()
    assert f[2] == pytest.approx(50.0, rel=1e-3)  # carries the load
    assert f[0] < 0 and abs(f[1]) < 0.5  # towards the axis
    # The 45° normal, to within the opening's facet angle.
    facet = (np.pi / 2) / cfg.opening_segments
    assert np.tan(np.pi / 4 - facet) <= -f[0] / f[2] <= np.tan(np.pi / 4 + facet)


def test_point_contact_does_not_see_the_bore():
    # Why hydroelastic: point contact uses the mesh's convex hull, a solid cylinder without a bore.
    cfg = ToolholderConfig(friction=0.0)
    sim, plant, tool, _ = _world(cfg, [50.0, 0.0, 0.0], contact_model="point")
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    plant.SetFreeBodyPose(ctx, tool, RigidTransform([0.0, 0.0, -cfg.bore_depth + cfg.tool_length / 2 + 1e-3]))
    sim.AdvanceTo(0.1)
    assert abs(tool.EvalPoseInWorld(ctx).translation()[0]) > 10 * cfg.clearance  # nothing held it


def test_profile_and_bad_geometry():
    cfg = ToolholderConfig()
    r = np.array([p[0] for p in HolderProfile(cfg)])
    assert np.isclose(r[3], cfg.tool_radius + cfg.clearance) and r.max() == cfg.outer_radius
    assert np.isclose(r[3] - r[1], cfg.seat_width)  # the seat ring round the bore's bottom edge
    with pytest.raises(ConfigError, match="toolholder.clearance"):
        ToolholderConfig(clearance=-1e-4).validate()
    with pytest.raises(ConfigError, match="toolholder.opening"):
        ToolholderConfig(opening="square").validate()
