"""Reporting a diverging simulation as such: which signal, at what time.

Example:
    >>> import numpy as np
    >>> from diagrams.divergence import CheckFinite
    >>> CheckFinite("joint_state", np.array([0.0, 1.0]), np.zeros((2, 2)))
"""

import numpy as np


class DivergenceError(RuntimeError):
    """A simulated signal became non-finite or left its physical range."""


def CheckFinite(name: str, times: np.ndarray, data: np.ndarray) -> None:
    """Raises DivergenceError if ``data`` (rows = channels, columns = samples) has a NaN/inf.

    Args:
        name: Signal name for the message.
        times: Sample times [s].
        data: Samples, shape (channels, len(times)).
    """
    bad = ~np.isfinite(data)
    if np.any(bad):
        col = int(np.argmax(np.any(bad, axis=0)))
        row = int(np.argmax(bad[:, col]))
        raise DivergenceError(f"simulation diverged: {name}[{row}] is {data[row, col]} at t = {times[col]:.4f} s")
