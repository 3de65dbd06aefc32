"""Offline signal processing of logged runs (channels x samples).

Examples:
    >>> import numpy as np
    >>> from basesense.diagrams.analysis.signals import LowPass
    >>> y = LowPass(np.ones((1, 5)), h=1e-3, tau=1e-2)
    >>> float(y[0, -1])
    1.0
"""

import numpy as np


def LowPass(x: np.ndarray, h: float, tau: float) -> np.ndarray:
    """First-order low-pass (time constant ``tau`` [s], exact discretization at ``h`` [s]) along the columns of
    ``x`` (channels x samples), started at the first sample. A cutoff f [Hz] is tau = 1/(2π f)."""
    a = 1.0 - np.exp(-h / tau)
    y = np.empty_like(x)
    y[:, 0] = x[:, 0]
    for k in range(1, x.shape[1]):
        y[:, k] = y[:, k - 1] + a * (x[:, k] - y[:, k - 1])
    return y
