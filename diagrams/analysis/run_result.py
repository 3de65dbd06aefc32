"""The result of one scenario run: its scores and its logged signals apart.

The way python-control's ``TimeResponseData`` keeps a response's outputs apart from its inputs, a run here keeps
its JSON-ready metrics (written to metrics.json as they are) apart from its logs (numpy arrays, for plots and
checks), so a caller never pops series out of the metrics.

Examples:
    >>> import numpy as np
    >>> from basesense.diagrams.analysis.run_result import RunResult
    >>> run = RunResult(metrics={"max_force_N": 12.5}, logs={"t": np.linspace(0.0, 1.0, 3)})
    >>> run.metrics["max_force_N"], run.logs["t"].shape
    (12.5, (3,))
"""

from dataclasses import dataclass


@dataclass
class RunResult:
    """One scenario run.

    Attributes:
        metrics: JSON-ready scores, units in their names (N, N·m, m, s, deg) or the scenario's docstring.
        logs: The logged signals by name, numpy arrays; each scenario's run function says which (a common time
            vector ``t`` [s] with series of shape (n, k), or per signal (times [s] (k), values (n x k))).
    """

    metrics: dict
    logs: dict
