"""A six-axis F/T sensor inside the arm's chain (the iCub paper's proximal F/T sensor).

``InsertChainSensor`` rewrites an arm URDF so that joint k drives a light sensor flange,
``link_k_ft`` (50 g), to which link k is welded by the fixed joint ``ft_sensor_k`` at link
k's origin: the sensor sits between joint k and its link. Drake reads the weld through its
reaction force (F on the child, link k, at the weld's child frame, expressed in it), which
``plants/ground_truth.py`` exports as ``true_chain_sensor_wrench``: the wrench the proximal
side applies to everything distal to the sensor, at link k's origin, in link k's frame,
[τ (N·m); f (N)].

Example:
    >>> from importlib import resources
    >>> from basesense.plants.chain_sensor import InsertChainSensor
    >>> text = resources.files("basesense.plants.models").joinpath("tx90l.urdf").read_text()
    >>> "ft_sensor_3" in InsertChainSensor(text, 3)
    True
"""

FLANGE_MASS = 0.05  # kg
FLANGE_INERTIA = 1e-5  # kg·m²


def InsertChainSensor(urdf: str, k: int) -> str:
    """The URDF text with the sensor flange inserted before link k (1..6).

    Raises:
        ValueError: if k is out of range or the URDF has no joint_k driving link_k.
    """
    if not 1 <= int(k) <= 6:
        raise ValueError(f"chain_sensor_link: {k} is not in 1..6")
    child = f'<child link="link_{k}"/>'
    head = urdf.find(f'<joint name="joint_{k}"')
    pos = urdf.find(child, head)
    if head < 0 or pos < 0:
        raise ValueError(f"chain_sensor_link: the URDF has no joint_{k} driving link_{k}")
    urdf = urdf[:pos] + f'<child link="link_{k}_ft"/>' + urdf[pos + len(child):]
    i = FLANGE_INERTIA
    addition = (
        f'  <link name="link_{k}_ft">\n    <inertial>\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        f'      <mass value="{FLANGE_MASS}"/>\n'
        f'      <inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/>\n    </inertial>\n  </link>\n'
        f'  <joint name="ft_sensor_{k}" type="fixed">\n    <parent link="link_{k}_ft"/>\n'
        f'    <child link="link_{k}"/>\n    <origin xyz="0 0 0" rpy="0 0 0"/>\n  </joint>\n'
    )  # fmt: skip
    end = urdf.rfind("</robot>")
    return urdf[:end] + addition + urdf[end:]
