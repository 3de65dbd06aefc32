"""The mounts a station can stand on: the plant side of the base-sensor plug-in registry.

A mount is a typed config variant. ``StationConfig.mount`` holds one of ``MOUNT_TYPES``, chosen in YAML by its
tag (``mount: !LoadCellMountConfig {cell_depth: 0.06}``) or, at its defaults, by its kind's name
(``mount: load_cells``, ``--mount load_cells``, ``StationConfig(mount="load_cells")``). Each config holds only
its own fields and says what the station needs of it:

- ``KIND`` (its name) and ``COMPLIANT`` (False: a weld read through its reaction force);
- ``validate()``, naming the field as ``mount.<field>``;
- a compliant mount: ``stiffness()`` (``MountStiffness`` at its elastic centre), ``p_BoCo_B()``, ``top_mass``,
  ``top_radius``;
- ``sensing_outputs()``: the ground-truth ports of its sensing elements, each a linear map of the elastic
  wrench on the top body at Co, in C [τ; f], or of the mount's deflection (``plants/ground_truth.py``).

The sensor side (electronics, reconstruction, estimate, calibration) is ``systems/base_sensors.py``'s
registry, keyed by these types. A new base sensor is a config module here plus its line in ``MOUNT_TYPES``, and
its sensor chain plus its line there.

Examples:
    >>> from basesense.plants.mounts import MountName, ResolveMount
    >>> cfg = ResolveMount("load_cells")
    >>> MountName(cfg), cfg.COMPLIANT
    ('load_cells', True)
"""

import functools
import operator

from basesense.plants.mount_force_plate import ForcePlateMountConfig
from basesense.plants.mount_ideal import IdealMountConfig
from basesense.plants.mount_load_cells import LoadCellMountConfig
from basesense.plants.mount_six_axis import SixAxisMountConfig
from basesense.plants.mount_spoke_plate import SpokePlateMountConfig
from basesense.plants.validation import resolve_kind

#: Every mount config type: the alternatives of ``StationConfig.mount``. A new mount adds its line here.
MOUNT_TYPES = (
    SixAxisMountConfig,
    LoadCellMountConfig,
    SpokePlateMountConfig,
    IdealMountConfig,
    ForcePlateMountConfig,
)
#: The typed variant of ``StationConfig.mount``: the Union of ``MOUNT_TYPES``.
MountConfig = functools.reduce(operator.or_, MOUNT_TYPES)
#: The mounts' names, in the order of ``MOUNT_TYPES``.
MOUNTS = tuple(t.KIND for t in MOUNT_TYPES)


def ResolveMount(value, field: str = "mount"):
    """The mount config for ``value``: a mount config (returned as is) or a kind's name (that config at its
    defaults).

    Raises:
        ConfigError: naming ``field`` and the known kinds.
    """
    return resolve_kind(field, value, MOUNT_TYPES)


def MountName(config) -> str:
    """The kind's name of a mount config (or of a kind's name)."""
    return ResolveMount(config).KIND
