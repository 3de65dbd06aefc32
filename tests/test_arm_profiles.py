"""Arm profiles (``plants/arm_profile.py``): the built-in arms' profiles against their published tables, a
profile's YAML round trip, the UR10 (a URDF nobody here wrote) against Pinocchio, and bad profiles refused."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.common.yaml import yaml_dump_typed

from basesense.diagrams.scenarios.static import RunStatic, StaticScenario
from basesense.plants.arm_profile import ArmProfile, LoadArm, LoadArmProfile, ProfilePath
from basesense.plants.arm_specs import arm_spec
from basesense.plants.chain_kinematics import arm_com
from basesense.plants.station import MakeStation, StationConfig
from basesense.plants.validation import ConfigError
from basesense.systems.arm_model import ArmModel

BUILTIN = ["puma560", "tx90l", "icub", "titan2"]


@pytest.mark.parametrize("arm", BUILTIN)
def test_builtin_profile_reads_the_published_tables(arm):
    # The profile's numpy model comes from the URDF text; the tables are arm_specs.py: independent paths to the
    # same numbers, equal to the URDF's 15 printed digits (1e-12 relative).
    loaded, table = LoadArm(arm).spec, arm_spec(arm)
    for a, b in zip(loaded.joints, table.joints, strict=True):
        for attr in ("p_PJ", "rpy_PJ", "axis", "lower", "upper", "effort", "velocity", "gear_ratio", "rotor_inertia"):
            np.testing.assert_allclose(getattr(a, attr), getattr(b, attr), rtol=1e-12, atol=1e-14, err_msg=attr)
    assert (loaded.tcp, loaded.flange, loaded.ft_sensor) == (table.tcp, table.flange, table.ft_sensor)
    assert loaded.model_bodies == table.model_bodies
    np.testing.assert_allclose(loaded.total_mass(), table.total_mass(), rtol=1e-12)
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = rng.uniform(-1.0, 1.0, 6)
        m_a, p_a = arm_com(loaded, q, np.eye(4))
        m_b, p_b = arm_com(table, q, np.eye(4))
        np.testing.assert_allclose(p_a, p_b, atol=1e-12)


@pytest.mark.parametrize("arm", ["tx90l", "ur10"])
def test_profile_yaml_round_trip_to_arm_model(arm, tmp_path):
    # YAML -> profile -> (dump, reload from another folder) -> URDF loaded -> ArmModel: the same arm.
    source = ProfilePath(arm)
    profile = LoadArmProfile(source)
    loaded = LoadArm(arm)
    profile.model = str(loaded.source.parent / profile.model) if "://" not in profile.model else profile.model
    profile.friction_file = str(loaded.friction_file)
    path = tmp_path / "my_arm.yaml"
    path.write_text(yaml_dump_typed(profile, defaults=ArmProfile()))
    assert LoadArmProfile(path) == profile
    q = np.array([0.1, -1.0, 1.2, -1.5, -1.4, 0.3])
    mine, builtin = ArmModel(str(path)), ArmModel(arm)
    np.testing.assert_allclose(mine.base_wrench(q), builtin.base_wrench(q), rtol=1e-14, atol=1e-12)
    assert mine.loaded.joint_names == builtin.loaded.joint_names


def test_ur10_canonical_names_and_drive_data():
    arm = LoadArm("ur10")
    assert arm.joint_names == (
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    )
    np.testing.assert_allclose(arm.effort_limits(), [330, 330, 150, 54, 54, 54])  # the URDF's
    np.testing.assert_allclose(arm.gear_ratios(), 101.0)  # the profile's
    station = MakeStation(StationConfig(arm="ur10", mount="ideal", q0=list(arm.profile.home)))
    plant = station.plant
    motors = [plant.GetJointActuatorByName(f"joint_{k}_motor", station.arm_instance) for k in range(1, 7)]
    # Rotor inertia of the profile reaches the plant: reflected G² J_m (a joint keeps its last actuator's).
    np.testing.assert_allclose(
        [m.default_rotor_inertia() * m.default_gear_ratio() ** 2 for m in motors],
        arm.reflected_rotor_inertia(),
        rtol=1e-12,
    )
    assert "world" not in [plant.get_body(b).name() for b in plant.GetBodyIndices(station.arm_instance)]


pin = pytest.importorskip("pinocchio", reason="Pinocchio (the dev extra) is the independent computation")


@pytest.mark.parametrize("q", [[0.0, -1.2, 1.4, -1.8, -1.5708, 0.0], [0.7, -0.4, 0.9, 0.3, 1.0, -0.5]])
def test_ur10_static_base_wrench_against_pinocchio(q):
    # The plant's ground truth on the ideal mount (a weld read through its reaction force) against Pinocchio's own
    # reading of the unmodified URDF (urdfdom): total mass and COM at the settled pose, f = -m g, τ = p_Cm × f.
    scenario = StaticScenario(station=StationConfig(arm="ur10", mount="ideal", q0=q), settle_time=1.0)
    metrics = RunStatic(scenario).metrics
    q_settled = np.array(metrics["q_settled_rad"])
    model = pin.buildModelFromUrdf(_ur10_urdf_path(LoadArm("ur10").profile.model))
    data = model.createData()
    assert [model.names[i] for i in range(1, 7)] == list(LoadArm("ur10").joint_names)
    com_moving = pin.centerOfMass(model, data, q_settled)  # the bodies that move (Pinocchio leaves out the root's)
    root = model.inertias[0]  # the base link, merged into the universe with the world link's weld
    mass = data.mass[0] + root.mass
    com = (data.mass[0] * com_moving + root.mass * root.lever) / mass
    f = np.array([0.0, 0.0, -mass * 9.81])
    expected = np.concatenate([np.cross(com, f), f])
    measured = np.array(metrics["base_wrench_measured"])
    # 1e-6 relative: the arm still moves at the readout by ~1e-9 rad/s (the UR10's asked figure, with margin).
    assert np.max(np.abs(measured - expected)) < 1e-6 * np.max(np.abs(expected))


def _ur10_urdf_path(uri: str) -> str:
    from basesense.plants.arm_profile import _resolve_uri

    return str(_resolve_uri(uri, Path("."), {}, "model"))


def _bad_profile(tmp_path, **changes) -> Path:
    loaded = LoadArm("ur10")
    profile = LoadArmProfile(ProfilePath("ur10"))
    profile.friction_file = str(loaded.friction_file)
    for key, value in changes.items():
        if key.startswith("joint0_"):
            setattr(profile.joints[0], key[len("joint0_") :], value)
        else:
            setattr(profile, key, value)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml_dump_typed(profile))
    return path


def _floating_urdf(tmp_path) -> str:
    text = Path(_ur10_urdf_path(LoadArm("ur10").profile.model)).read_text()
    text = text.replace('<joint name="world_joint" type="fixed">', '<joint name="world_joint" type="floating">')
    path = tmp_path / "floating.urdf"
    path.write_text(text.replace("package://example-robot-data", str(_ur10_urdf_path("package://example-robot-data"))))
    return str(path)


BAD = [
    ({"model": "/nonexistent/arm.urdf"}, "model: '/nonexistent/arm.urdf' is not a file"),
    ({"joint0_name": "hip_joint"}, "joints[0].name: the model has no joint 'hip_joint'"),
    ({"tcp": "gripper_tip"}, "tcp: the model has no link 'gripper_tip'"),
    ({"joint0_gear_ratio": 0.0}, "joints[0].gear_ratio: 0"),
    ({"joint0_effort": float("inf")}, "joints[0].effort"),
    ({"joints": []}, "joints: 0 given; the library's scenarios need 6"),
    ({"base_link": "shoulder_link"}, "base_link: 'shoulder_link' hangs from 'base_link'"),
]


@pytest.mark.parametrize("changes, message", BAD, ids=[m.split(":")[0] for _, m in BAD])
def test_bad_profile_is_refused_naming_the_field(tmp_path, changes, message):
    path = _bad_profile(tmp_path, **changes)
    with pytest.raises(ConfigError, match=None) as info:
        LoadArm(str(path))
    assert message in str(info.value)


def test_floating_base_is_refused(tmp_path):
    path = _bad_profile(tmp_path, model=_floating_urdf(tmp_path))
    with pytest.raises(ConfigError, match="joint 'world_joint' is floating"):
        LoadArm(str(path))


def test_bad_profile_exits_2_on_the_command_line_before_running(tmp_path):
    path = _bad_profile(tmp_path, joint0_gear_ratio=0.0)
    out = tmp_path / "out"
    run = subprocess.run(
        [sys.executable, "-m", "basesense.diagrams", "static", "--arm", str(path), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 2
    assert run.stderr.strip().count("\n") == 0 and "joints[0].gear_ratio: 0" in run.stderr
    assert not out.exists()


def test_a_mesh_drake_cannot_read_is_skipped_with_one_warning(tmp_path):
    # An Ogre .mesh (ROS's older visuals) on two links: the model loads without them, one warning for the model.
    text = Path(_ur10_urdf_path(LoadArm("ur10").profile.model)).read_text()
    text = text.replace("package://example-robot-data", str(_ur10_urdf_path("package://example-robot-data")))
    text = text.replace("visual/base.dae", "visual/base.mesh").replace("visual/forearm.dae", "visual/forearm.mesh")
    urdf = tmp_path / "ur10_ogre.urdf"
    urdf.write_text(text)
    path = _bad_profile(tmp_path, model=str(urdf))
    with pytest.warns(UserWarning, match="2 visual meshes Drake cannot read are left out") as record:
        arm = LoadArm(str(path))
    assert len(record) == 1 and len(arm.skipped_meshes) == 2
    ArmModel(str(path))  # and Drake builds it


def test_a_package_named_in_the_profile_is_found_from_the_profiles_folder(tmp_path):
    # packages: maps a package:// name to a folder relative to the profile (here a link to the UR10's package).
    share = Path(_ur10_urdf_path("package://example-robot-data"))
    (tmp_path / "vendor").mkdir()
    (tmp_path / "vendor" / "my_robots").symlink_to(share)
    path = _bad_profile(
        tmp_path,
        model="package://my_robots/robots/ur_description/urdf/ur10_robot.urdf",
        packages={"my_robots": "vendor/my_robots"},
    )
    np.testing.assert_allclose(ArmModel(str(path)).base_wrench(np.zeros(6)), ArmModel("ur10").base_wrench(np.zeros(6)))
