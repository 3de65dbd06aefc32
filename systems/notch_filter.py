"""A digital notch filter on a sampled signal: the base mode taken out of a wrench estimate.

Gattringer et al. 2021 (§8) found the four-spoke plate "too compliant" for dynamic use: the arm on it rings at
the base's lowest modes, which the base sensor reads as a wrench the EE never felt, and they say a notch filter
would be needed. This is that filter, one second-order section per channel (the audio-EQ cookbook's notch,
R. Bristow-Johnson): with ω₀ = 2π f₀ h and α = sin(ω₀)/(2Q),

    H(z) = (1 - 2 cos ω₀ z⁻¹ + z⁻²) / ((1 + α) - 2 cos ω₀ z⁻¹ + (1 - α) z⁻²),

the bilinear transform of the analog notch (s² + ω²)/(s² + (ω/Q) s + ω²) prewarped at f₀: an exact zero at f₀
[Hz], unit gain at DC and at Nyquist, and a -3 dB band of width ≈ f₀/Q around f₀ (exact in the prewarped
frequency). A lower Q is wider and costs more phase below f₀ (the loop the estimate closes sees it as delay): at
f₀/5 a Q of 1 lags 12°, a Q of 4 3° (34° and 9° at f₀/2). ``NotchFilter`` is Drake's discrete ``LinearSystem``
of that section (a C++ primitive: no Python per tick); ``NotchFilterSignal`` applies the same difference equation to
a logged signal offline.

Input ports:
    u: The signal (n), any units.

Output ports:
    y: The notched signal (n), same units (direct feedthrough: no delay beyond the filter's own phase).

Examples:
    >>> import numpy as np
    >>> from basesense.systems.notch_filter import NotchCoefficients, NotchFilterConfig
    >>> b, a = NotchCoefficients(NotchFilterConfig(frequency_hz=8.6, quality=1.0), period=4e-4)
    >>> z = np.exp(2j * np.pi * 8.6 * 4e-4)
    >>> bool(abs(np.polyval(b, z) / np.polyval(a, z)) < 1e-12), round(float(sum(b) / sum(a)), 12)
    (True, 1.0)
"""

from dataclasses import dataclass

import numpy as np
from pydrake.systems.primitives import LinearSystem
from scipy.signal import lfilter

from basesense.plants.validation import ConfigError, check_scalar, show


@dataclass
class NotchFilterConfig:
    """One notch.

    Attributes:
        frequency_hz: The notch frequency f₀ [Hz]: the base mode to take out (``plants/mount_modes.py``'s
            ``MountModes`` gives it for an arm at a pose); below the Nyquist frequency of the filter's period.
        quality: Q = f₀ / (-3 dB bandwidth) [-]; 1 takes out a band about an octave wide (the base's modes move
            with the pose and the payload, so a wide notch), higher is narrower and lags less below f₀.
    """

    frequency_hz: float = 10.0
    quality: float = 1.0

    def validate(self, period: float | None = None) -> None:
        """Raises ConfigError naming the first bad field; with ``period`` [s], also a notch at or above Nyquist."""
        check_scalar("frequency_hz", self.frequency_hz, positive=True)
        check_scalar("quality", self.quality, positive=True)
        if period is not None and self.frequency_hz >= 0.5 / period:
            raise ConfigError(
                f"frequency_hz: {show(self.frequency_hz)} Hz is not below the Nyquist frequency "
                f"{show(0.5 / period)} Hz of the {show(period)} s sampling"
            )


def NotchCoefficients(config: NotchFilterConfig, period: float) -> tuple[np.ndarray, np.ndarray]:
    """(b, a): the section's numerator and denominator in powers of z⁻¹, normalized to a[0] = 1, for sampling
    every ``period`` [s] (module docstring)."""
    check_scalar("period", period, positive=True)
    config.validate(period)
    w0 = 2.0 * np.pi * config.frequency_hz * period
    alpha = np.sin(w0) / (2.0 * config.quality)
    b = np.array([1.0, -2.0 * np.cos(w0), 1.0])
    a = np.array([1.0 + alpha, -2.0 * np.cos(w0), 1.0 - alpha])
    return b / a[0], a / a[0]


def NotchResponse(config: NotchFilterConfig, period: float, frequency_hz) -> np.ndarray:
    """The section's complex frequency response H(e^{jωh}) at ``frequency_hz`` [Hz] (scalar or array)."""
    b, a = NotchCoefficients(config, period)
    z = np.exp(2j * np.pi * np.asarray(frequency_hz, float) * period)
    return np.polyval(b[::-1], 1 / z) / np.polyval(a[::-1], 1 / z)


def NotchFilter(config: NotchFilterConfig, size: int, period: float) -> LinearSystem:
    """Drake's discrete ``LinearSystem`` notching each of ``size`` channels, updated every ``period`` [s] (the
    period of the system it follows: systems acting at one instant share a period).

    Direct form II transposed per channel, y = b₀u + s₁, s₁⁺ = (b₁ - a₁b₀)u - a₁s₁ + s₂, s₂⁺ = (b₂ - a₂b₀)u - a₂s₁,
    with the state at zero at the start (a constant input then rings down with the notch's time constant
    ~Q/(π f₀); start it on a signal near zero, after the compensation).

    Examples:
        >>> from basesense.systems.notch_filter import NotchFilter, NotchFilterConfig
        >>> NotchFilter(NotchFilterConfig(frequency_hz=9.0), size=3, period=4e-4).get_input_port().size()
        3
    """
    b, a = NotchCoefficients(config, period)
    A1 = np.array([[-a[1], 1.0], [-a[2], 0.0]])
    B1 = np.array([[b[1] - a[1] * b[0]], [b[2] - a[2] * b[0]]])
    C1 = np.array([[1.0, 0.0]])
    n = int(size)
    if n < 1:
        raise ConfigError(f"size: {n} must be >= 1")
    eye = np.eye(n)
    return LinearSystem(np.kron(eye, A1), np.kron(eye, B1), np.kron(eye, C1), b[0] * eye, float(period))


def NotchFilterSignal(x: np.ndarray, config: NotchFilterConfig, period: float) -> np.ndarray:
    """The notch applied offline to the rows of ``x`` (channels x samples, sampled every ``period`` [s]), from a
    zero state like ``NotchFilter``, less the first sample and added back after (so a constant offset does not
    ring)."""
    x = np.atleast_2d(np.asarray(x, float))
    b, a = NotchCoefficients(config, period)
    x0 = x[:, :1]
    return lfilter(b, a, x - x0, axis=1) + x0
