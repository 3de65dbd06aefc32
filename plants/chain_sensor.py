"""A six-axis F/T sensor inside the arm's chain (the iCub paper's proximal F/T sensor).

``InsertChainSensor`` rewrites an arm URDF so that joint k drives a light sensor flange,
``link_k_ft`` (50 g), to which link k is welded by the fixed joint ``ft_sensor_k`` at link
k's origin: the sensor sits between joint k and its link. Drake reads the weld through its
reaction force (F on the child, link k, at the weld's child frame, expressed in it), which
``plants/ground_truth.py`` exports as ``true_chain_sensor_wrench``: the wrench the proximal
side applies to everything distal to the sensor, at link k's origin, in link k's frame,
[τ (N·m); f (N)].

Examples:
    >>> from importlib import resources
    >>> from basesense.plants.chain_sensor import InsertChainSensor
    >>> text = resources.files("basesense.plants.models").joinpath("tx90l.urdf").read_text()
    >>> "ft_sensor_3" in InsertChainSensor(text, 3)
    True
"""

import xml.etree.ElementTree as ET

ET.register_namespace("drake", "http://drake.mit.edu")  # Drake reads its URDF extensions by this prefix

FLANGE_MASS = 0.05  # kg
FLANGE_INERTIA = 1e-5  # kg·m²


def InsertChainSensor(urdf: str, k: int) -> str:
    """The URDF text with the sensor flange inserted before link k (1..6).

    Raises:
        ValueError: if k is out of range or the URDF has no joint_k driving link_k.
    """
    if not 1 <= int(k) <= 6:
        raise ValueError(f"chain_sensor_link: {k} is not in 1..6")
    root = ET.fromstring(urdf)
    joint = root.find(f"./joint[@name='joint_{k}']")
    child = joint.find("child") if joint is not None else None
    if child is None or child.get("link") != f"link_{k}":
        raise ValueError(f"chain_sensor_link: the URDF has no joint_{k} driving link_{k}")
    child.set("link", f"link_{k}_ft")
    i = str(FLANGE_INERTIA)
    link = ET.SubElement(root, "link", name=f"link_{k}_ft")
    inertial = ET.SubElement(link, "inertial")
    ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=str(FLANGE_MASS))
    ET.SubElement(inertial, "inertia", ixx=i, iyy=i, izz=i, ixy="0", ixz="0", iyz="0")
    weld = ET.SubElement(root, "joint", name=f"ft_sensor_{k}", type="fixed")
    ET.SubElement(weld, "parent", link=f"link_{k}_ft")
    ET.SubElement(weld, "child", link=f"link_{k}")
    ET.SubElement(weld, "origin", xyz="0 0 0", rpy="0 0 0")
    return ET.tostring(root, encoding="unicode")
