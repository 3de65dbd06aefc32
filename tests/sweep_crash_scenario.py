"""A scenario whose worker process dies for one value (for the sweep's retry test).

Used as ``tests.sweep_crash_scenario:SPEC``: a sweep worker imports it by name.
"""

import os
import time
from dataclasses import dataclass

from basesense.diagrams.analysis.registry import ScenarioSpec


@dataclass
class CrashConfig:
    """Attributes:
    value: Any number; ``crash_at`` kills the worker process.
    crash_at: The value at which the worker exits abruptly.
    sleep: Seconds the other points take (so a neighbour is in flight when the crash hits).
    """

    value: float = 0.0
    crash_at: float = -1.0
    sleep: float = 0.0

    def validate(self) -> None:
        pass


def _run(config: CrashConfig) -> dict:
    if config.value == config.crash_at:
        os._exit(3)  # a segfault or OOM kill looks the same to the pool
    time.sleep(config.sleep)
    return {"square": config.value**2}


SPEC = ScenarioSpec(
    name="crash",
    description="dies at crash_at",
    config_type=CrashConfig,
    run=_run,
    operating_point=None,
    units={},
    metrics=("square",),
)
