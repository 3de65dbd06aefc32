"""The notch filter against the bilinear transform of its analog prototype, and Drake's system against the same
difference equation run offline."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, Sine

from basesense.plants.validation import ConfigError
from basesense.systems.notch_filter import (
    NotchCoefficients,
    NotchFilter,
    NotchFilterConfig,
    NotchFilterSignal,
    NotchResponse,
)

H = 4e-4  # the control period [s]


@pytest.mark.parametrize("quality", [0.7, 1.0, 4.0])
def test_response_is_the_prewarped_analog_notch(quality):
    """H(e^{jωh}) = H_a(jΩ) with H_a(s) = (s² + 1)/(s² + s/Q + 1) and Ω = tan(ωh/2)/tan(ω₀h/2): the bilinear
    transform prewarped at f₀ (an identity, so the tolerance is rounding)."""
    cfg = NotchFilterConfig(frequency_hz=8.6, quality=quality)
    f = np.array([0.1, 1.0, 5.0, 8.0, 8.6, 9.0, 20.0, 300.0, 1200.0])
    omega = np.tan(np.pi * f * H) / np.tan(np.pi * cfg.frequency_hz * H)
    s = 1j * omega
    analog = (s**2 + 1) / (s**2 + s / quality + 1)
    np.testing.assert_allclose(NotchResponse(cfg, H, f), analog, atol=1e-9)
    assert abs(NotchResponse(cfg, H, cfg.frequency_hz)) < 1e-12
    b, a = NotchCoefficients(cfg, H)
    assert np.sum(b) / np.sum(a) == pytest.approx(1.0, abs=1e-12)  # DC gain
    # -3 dB edges of the analog prototype: Ω = √(1 + 1/4Q²) ± 1/2Q.
    for edge in (np.sqrt(1 + 0.25 / quality**2) + 0.5 / quality, np.sqrt(1 + 0.25 / quality**2) - 0.5 / quality):
        f_edge = np.arctan(edge * np.tan(np.pi * cfg.frequency_hz * H)) / (np.pi * H)
        assert abs(NotchResponse(cfg, H, f_edge)) == pytest.approx(np.sqrt(0.5), abs=1e-9)


def test_drake_system_matches_the_offline_filter_and_removes_its_frequency():
    """Drake's LinearSystem, fed a sine at f₀ plus one at f₀/10, in simulation: the same samples as the offline
    difference equation (scipy's lfilter, rounding apart), f₀ gone after the transient (a Q of 1 at 8.6 Hz decays
    as exp(-π f₀ t / Q): 1e-5 after 0.45 s), the slow sine through at |H|."""
    cfg = NotchFilterConfig(frequency_hz=8.6, quality=1.0)
    b = DiagramBuilder()
    sine = b.AddSystem(Sine([1.0, 0.5], [2 * np.pi * 8.6, 2 * np.pi * 0.86], [0.0, 0.0], is_time_based=True))
    notch = b.AddSystem(NotchFilter(cfg, 2, H))
    b.Connect(sine.get_output_port(0), notch.get_input_port())
    log = LogVectorOutput(notch.get_output_port(), b, H)
    log_in = LogVectorOutput(sine.get_output_port(0), b, H)
    sim = Simulator(b.Build())
    sim.AdvanceTo(1.5)
    y, u = log.FindLog(sim.get_context()).data(), log_in.FindLog(sim.get_context()).data()
    t = log.FindLog(sim.get_context()).sample_times()
    np.testing.assert_allclose(y, NotchFilterSignal(u, cfg, H), atol=1e-9)
    late = t > 1.0
    assert np.max(np.abs(y[0, late])) < 1e-4
    gain = abs(NotchResponse(cfg, H, 0.86))
    assert np.max(np.abs(y[1, late])) == pytest.approx(0.5 * gain, rel=2e-3)  # the sampled peak, 0.86 Hz at 2.5 kHz


def test_bad_notch_is_refused_naming_the_field():
    with pytest.raises(ConfigError, match="^frequency_hz: .*Nyquist"):
        NotchFilterConfig(frequency_hz=1300.0).validate(H)
    with pytest.raises(ConfigError, match="^quality"):
        NotchFilterConfig(quality=0.0).validate()
