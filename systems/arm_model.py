"""The estimators' own copy of an arm: a continuous MultibodyPlant welded at B = W.

Estimators never use the simulator's plant. ``ArmModel`` loads the arm's URDF on its own,
optionally with seeded errors in the link masses and COMs (a real robot model is never
exact), and offers the kinematics and rigid-body quantities the estimators need.

Examples:
    >>> from basesense.systems.arm_model import ArmModel
    >>> model = ArmModel("tx90l")
    >>> model.set_q([0, 0.5, 0.5, 0, 0.5, 0])
    >>> round(float(model.p_BoEo()[2]), 3) > 0
    True
"""

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces, PrismaticJoint, RevoluteJoint, SpatialInertia
from pydrake.systems.framework import LeafSystem

from basesense.plants.arm_profile import LoadArm
from basesense.plants.validation import ConfigError


def _finite(name: str, x) -> np.ndarray:
    """``x`` as a float array, or ValueError if a value is not finite (Drake's SetPositions would abort)."""
    x = np.asarray(x, float)
    if not np.all(np.isfinite(x)):
        raise ValueError(f"ArmModel: {name} not finite: {x.tolist()} (a diverging loop feeds the model)")
    return x


@dataclass
class ArmModel:
    """The estimator's own copy of an arm: a continuous MultibodyPlant welded at B = W.

    Attributes:
        arm: A built-in arm (``puma560``, ``tx90l``, ``icub``, ``titan2``, ``ur10``) or a profile's path
            (``plants/arm_profile.py``).
        mass_error: Relative bound of the seeded per-link mass error [-] (0: exact model).
        com_error: Bound of the seeded per-link COM offset [m].
        seed: Seeds the errors.
        tool_mass: A known payload at the TCP [kg] (0: none), a solid sphere as in
            ``basesense.plants.station.ToolConfig``.
        p_TcpToolcm: Its COM in the TCP frame [m].
        tool_radius: Its sphere radius [m].
    """

    arm: str
    mass_error: float = 0.0
    com_error: float = 0.0
    seed: int = 0
    tool_mass: float = 0.0
    p_TcpToolcm: tuple = (0.0, 0.0, 0.05)
    tool_radius: float = 0.04

    def _add_tool(self, plant, instance) -> None:
        if self.tool_mass > 0:
            tool = plant.AddRigidBody(
                "tool", instance, SpatialInertia.SolidSphereWithMass(self.tool_mass, self.tool_radius)
            )
            plant.WeldFrames(
                plant.GetFrameByName(self.loaded.spec.tcp, instance),
                tool.body_frame(),
                RigidTransform(np.asarray(self.p_TcpToolcm, float)),
            )

    def __post_init__(self):
        try:
            self.loaded = LoadArm(self.arm)
        except ConfigError as e:
            raise ValueError(f"ArmModel: {e}") from None
        if not (np.isfinite(self.mass_error) and 0 <= self.mass_error < 1):
            raise ValueError(
                f"ArmModel: mass_error {float(self.mass_error)!r} must lie in [0, 1) (a relative bound; "
                "at 1 or more a link's mass may reach zero)"
            )
        if not (np.isfinite(self.com_error) and self.com_error >= 0):
            raise ValueError(f"ArmModel: com_error {float(self.com_error)!r} must be finite and >= 0 [m]")
        if not (np.isfinite(self.tool_mass) and self.tool_mass >= 0):
            raise ValueError(f"ArmModel: tool_mass {float(self.tool_mass)!r} must be finite and >= 0 [kg]")
        self.plant = MultibodyPlant(0.0)
        self.instance = Parser(self.plant).AddModelsFromString(self.loaded.urdf_text, "urdf")[0]
        self.plant.WeldFrames(self.plant.world_frame(), self.plant.GetFrameByName("base_link", self.instance))
        self._add_tool(self.plant, self.instance)
        self.plant.Finalize()
        self.context = self.plant.CreateDefaultContext()
        self.tcp = self.plant.GetFrameByName(self.loaded.spec.tcp, self.instance)
        if self.mass_error > 0 or self.com_error > 0:
            rng = np.random.default_rng([int(self.seed), 505])
            for name in self._link_names():
                body = self.plant.GetBodyByName(name, self.instance)
                M = body.default_spatial_inertia()
                m = M.get_mass() * (1 + rng.uniform(-self.mass_error, self.mass_error))
                com = M.get_com() + rng.uniform(-self.com_error, self.com_error, 3)
                I_cm = M.Shift(M.get_com()).CalcRotationalInertia()
                body.SetSpatialInertiaInBodyFrame(self.context, SpatialInertia.MakeFromCentralInertia(m, com, I_cm))

    def _link_names(self) -> list[str]:
        """The bodies that are links of the arm: the base, links 1..6 and the spec's ``model_bodies`` (the iCub's
        upper arm and hand; a tool or gripper is not among them)."""
        return ["base_link"] + [f"link_{k}" for k in range(1, 7)] + list(self.loaded.spec.model_bodies)

    def set_q(self, q) -> None:
        """Sets the joint angles [rad].

        Raises:
            ValueError: an angle is not finite (a diverging loop fed it; Drake would abort the process).
        """
        self.plant.SetPositions(self.context, self.instance, _finite("joint angles", q))

    def p_BoEo(self) -> np.ndarray:
        """TCP position in B = W [m]."""
        return self.plant.CalcRelativeTransform(self.context, self.plant.world_frame(), self.tcp).translation()

    def p_BoLink(self, k: int | str) -> np.ndarray:
        """Origin of link k (1..6), or of the body named k (the iCub's ``upper_arm``), in B [m]."""
        frame = self.plant.GetFrameByName(f"link_{k}" if isinstance(k, int) else k, self.instance)
        return self.plant.CalcRelativeTransform(self.context, self.plant.world_frame(), frame).translation()

    def jacobian(self) -> np.ndarray:
        """Geometric Jacobian of the TCP, [ω; v] in W, w.r.t. the joint velocities (6 x 6)."""
        return self.plant.CalcJacobianSpatialVelocity(
            self.context,
            JacobianWrtVariable.kV,
            self.tcp,
            np.zeros(3),
            self.plant.world_frame(),
            self.plant.world_frame(),
        )

    def joint(self, i: int):
        """Joint i (1..6)."""
        return self.plant.GetJointByName(f"joint_{i}", self.instance)

    def joint_axis_W(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """(unit axis, origin) of joint i (1..6) in W at the current state [-, m]."""
        joint = self.joint(i)
        X_WJ = self.plant.CalcRelativeTransform(self.context, self.plant.world_frame(), joint.frame_on_child())
        return X_WJ.rotation().matrix() @ joint.revolute_axis(), X_WJ.translation()

    def outboard_bodies(self, body) -> list:
        """``body`` and every body that hangs from it (the sub-chain it carries), in body-index order (the
        topology is fixed: computed once per body)."""
        if getattr(self, "_outboard", None) is None:
            self._outboard, self._children = {}, {}
            for index in self.plant.GetJointIndices(self.instance):
                joint = self.plant.get_joint(index)
                self._children.setdefault(int(joint.parent_body().index()), []).append(joint.child_body())
        key = int(body.index())
        if key not in self._outboard:
            out, stack = [], [body]
            while stack:
                b = stack.pop()
                out.append(b)
                stack.extend(self._children.get(int(b.index()), []))
            self._outboard[key] = sorted(out, key=lambda b: int(b.index()))
        return self._outboard[key]

    def proximal_bodies(self, i: int) -> list:
        """Bodies on the base side of joint i (1..6): the base link, links 1..i-1 and what is welded to them
        (the iCub's upper arm for its elbow), massless frames left out (computed once per joint)."""
        if getattr(self, "_proximal", None) is None:
            self._proximal = {}
        if i not in self._proximal:
            distal = {int(b.index()) for b in self.outboard_bodies(self.joint(i).child_body())}
            bodies = [self.plant.get_body(k) for k in self.plant.GetBodyIndices(self.instance)]
            self._proximal[i] = [b for b in bodies if int(b.index()) not in distal and b.default_mass() > 0]
        return self._proximal[i]

    def set_state(self, q, v=None) -> None:
        """Sets joint angles [rad] and speeds [rad/s] (zero if None); a value that is not finite raises ValueError."""
        self.plant.SetPositions(self.context, self.instance, _finite("joint angles", q))
        self.plant.SetVelocities(self.context, self.instance, np.zeros(6) if v is None else _finite("joint speeds", v))

    def _mounted(self):
        """A second copy of the arm on six zero-position joints (x, y, z, rx, ry, rz) at Bo, built once.

        Its inverse dynamics gives the wrench the base must apply to the arm as the six
        generalized forces of those joints, in C++ (~tens of µs).
        """
        if getattr(self, "_mount_plant", None) is None:
            plant = MultibodyPlant(0.0)
            instance = Parser(plant).AddModelsFromString(self.loaded.urdf_text, "urdf")[0]
            parent = plant.world_frame()
            axes = np.eye(3)
            for i in range(5):
                body = plant.AddRigidBody(f"base_dof_{i}", instance, SpatialInertia.Zero())
                joint_type = PrismaticJoint if i < 3 else RevoluteJoint
                plant.AddJoint(joint_type(f"base_joint_{i}", parent, body.body_frame(), axes[i % 3]))
                parent = body.body_frame()
            plant.AddJoint(RevoluteJoint("base_joint_5", parent, plant.GetFrameByName("base_link", instance), axes[2]))
            self._add_tool(plant, instance)
            plant.Finalize()
            context = plant.CreateDefaultContext()
            for name in self._link_names():
                mine = self.plant.GetBodyByName(name, self.instance).CalcSpatialInertiaInBodyFrame(self.context)
                plant.GetBodyByName(name, instance).SetSpatialInertiaInBodyFrame(context, mine)
            # Link dynamics only: a rotor's reflected inertia acts inside its drive, not across the joint.
            for k in range(1, 7):
                plant.GetJointActuatorByName(f"joint_{k}_motor", instance).SetRotorInertia(context, 0.0)
            self._mount_plant, self._mount_context = plant, context
        return self._mount_plant, self._mount_context

    def inverse_dynamics(self, q, v=None, vdot=None) -> tuple[np.ndarray, np.ndarray]:
        """(F_B,rob, τ_model): the arm's own wrench on the sensor [τ (N·m); f (N)] at Bo in B, and the
        joint torques [N·m] the model needs for this motion (gravity, Coriolis, inertia; no damping).

        One inverse-dynamics call of the base-mounted copy, in C++ (~20 µs).
        """
        plant, ctx = self._mounted()
        plant.SetPositions(ctx, np.concatenate([np.zeros(6), np.asarray(q, float)]))
        if v is None and vdot is None:  # at rest: inverse dynamics is minus the gravity forces, exactly
            tau = -plant.CalcGravityGeneralizedForces(ctx)
            return -np.concatenate([tau[3:6], tau[0:3]]), tau[6:]
        plant.SetVelocities(ctx, np.concatenate([np.zeros(6), np.zeros(6) if v is None else np.asarray(v, float)]))
        vdot_all = np.concatenate([np.zeros(6), np.zeros(6) if vdot is None else np.asarray(vdot, float)])
        forces = MultibodyForces(plant)
        forces.mutable_generalized_forces()[:] = plant.CalcGravityGeneralizedForces(ctx)
        tau = plant.CalcInverseDynamics(ctx, vdot_all, forces)
        # Base-joint forces: the sensor's (f, τ) on the arm; the arm's on the sensor is minus that.
        return -np.concatenate([tau[3:6], tau[0:3]]), tau[6:]

    def base_wrench(self, q, v=None, vdot=None) -> np.ndarray:
        """F_B,rob [τ (N·m); f (N)] at Bo in B from q, q̇, q̈ (zeros when None); see ``inverse_dynamics``."""
        return self.inverse_dynamics(q, v, vdot)[0]


class ModelTcpPosition(LeafSystem):
    """p_BoEo_B [m] from the encoder angles through the model's kinematics (B = W), for the EE solver.

    Input ports:
        joint_state: [q (rad); v (rad/s)] (12).

    Output ports:
        p_BoEo_B: TCP position in B [m] (3).

    Examples:
        >>> from basesense.systems.arm_model import ArmModel, ModelTcpPosition
        >>> ModelTcpPosition(ArmModel("tx90l")).GetOutputPort("p_BoEo_B").size()
        3
    """

    def __init__(self, model: ArmModel):
        super().__init__()
        self._model = model
        self._x = self.DeclareVectorInputPort("joint_state", 12)
        self.DeclareVectorOutputPort("p_BoEo_B", 3, self._calc)

    def _calc(self, context, output) -> None:
        self._model.set_q(self._x.Eval(context)[:6])
        output.SetFromVector(self._model.p_BoEo())
