"""Amplifier, noise and ADC of a bridge input channel (shared by the load cells and the plate).

Per channel: the bridge output v_b [V] gets white input-referred noise of density e_n
[V/√Hz] over the anti-alias bandwidth B = 1/(2·period) (σ = e_n √B, drawn once per
sample from a seeded generator), an amplifier of gain A, and an ADC of ``adc_bits`` over
±``adc_range`` [V]: clipped there (flagged) and rounded to LSB = 2·range/2^bits. The
reading is reported back at the bridge, v = code·LSB/A [V], which is what the papers'
calibration equations call the voltage.

Defaults [EST]: e_n = 50 nV/√Hz (instrumentation amplifier plus excitation noise; a
350 Ω bridge's own Johnson noise is 2.4 nV/√Hz), A = 400, 16 bits over ±10 V (LSB
0.305 mV, 0.76 µV at the bridge, [DER] parameters.md §3.5).

Examples:
    >>> import numpy as np
    >>> from basesense.systems.bridge_electronics import BridgeChannelConfig, Digitize
    >>> cfg = BridgeChannelConfig(noise_density=0.0)
    >>> v, clipped = Digitize(np.array([1e-3, 0.1]), cfg, np.zeros(2))
    >>> bool(clipped[1]), bool(abs(v[0] - 1e-3) < cfg.lsb_at_bridge())
    (True, True)
"""

from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import LeafSystem

from basesense.plants.validation import ConfigError, check_choice, check_scalar

#: The faults a channel can be given (``ChannelFault.kind``).
FAULT_KINDS = ("dead", "stuck", "saturated")


@dataclass
class ChannelFault:
    """A fault injected into one bridge channel from ``time`` on (for fault-handling studies).

    Attributes:
        channel: The channel's index (0-based: cell 1 is 0).
        time: When it starts [s].
        kind: ``dead`` (a broken wire or a lost amplifier: the reading is NaN), ``stuck`` (the ADC keeps its last
            code) or ``saturated`` (the input at full scale: the reading at +range, the over-range flag set).
    """

    channel: int = 0
    time: float = 0.0
    kind: str = "dead"

    def validate(self, prefix: str = "") -> None:
        """Raises ConfigError naming the first bad field."""
        if not isinstance(self.channel, int) or self.channel < 0:
            raise ConfigError(f"{prefix}channel: {self.channel!r} must be an integer >= 0")
        check_scalar(f"{prefix}time", self.time, nonnegative=True)
        check_choice(f"{prefix}kind", self.kind, FAULT_KINDS)


@dataclass
class BridgeChannelConfig:
    """Amplifier and ADC of one bridge channel.

    Attributes:
        noise_density: Input-referred white noise e_n [V/√Hz].
        amplifier_gain: A [-].
        adc_bits: ADC resolution [bits].
        adc_range: ADC input range ±adc_range [V].
        faults: Faults injected into the channels (``ChannelFault``); none by default.
    """

    noise_density: float = 50e-9
    amplifier_gain: float = 400.0
    adc_bits: int = 16
    adc_range: float = 10.0
    faults: list[ChannelFault] = field(default_factory=list)

    def validate(self, prefix: str = "", channels: int | None = None) -> None:
        """Raises ConfigError naming the first bad field; with ``channels`` (how many the sensor has), also a
        fault on a channel it does not have."""
        check_scalar(f"{prefix}noise_density", self.noise_density, nonnegative=True)
        check_scalar(f"{prefix}amplifier_gain", self.amplifier_gain, positive=True)
        check_scalar(f"{prefix}adc_bits", self.adc_bits, positive=True)
        check_scalar(f"{prefix}adc_range", self.adc_range, positive=True)
        for i, fault in enumerate(self.faults):
            fault.validate(f"{prefix}faults[{i}].")
            if channels is not None and fault.channel >= channels:
                raise ConfigError(
                    f"{prefix}faults[{i}].channel: {fault.channel} is not below the sensor's {channels} channels"
                )

    def lsb_at_bridge(self) -> float:
        """One ADC step referred to the bridge output [V]."""
        return 2.0 * self.adc_range / 2**self.adc_bits / self.amplifier_gain

    def noise_sigma(self, period: float) -> float:
        """Per-sample noise σ at the bridge [V] for sampling at ``period`` [s] (bandwidth 1/(2 period))."""
        return self.noise_density * np.sqrt(0.5 / period)

    def reading_sigma(self, period: float) -> float:
        """Per-sample σ of a reading [V]: noise and quantization (LSB/√12) combined."""
        return float(np.hypot(self.noise_sigma(period), self.lsb_at_bridge() / np.sqrt(12.0)))


def Digitize(v_bridge: np.ndarray, config: BridgeChannelConfig, noise: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(reading at the bridge [V], clipped flags) for bridge outputs v_bridge [V] plus ``noise`` [V]."""
    v_amp = config.amplifier_gain * (np.asarray(v_bridge, float) + noise)
    clipped = np.abs(v_amp) > config.adc_range
    v_amp = np.clip(v_amp, -config.adc_range, config.adc_range)
    lsb = 2.0 * config.adc_range / 2**config.adc_bits
    code = np.round(v_amp / lsb)
    return code * lsb / config.amplifier_gain, clipped


class SampledBridges(LeafSystem):
    """n bridge channels sampled and held every ``period``: input -> analog model -> noise -> ADC.

    The shared machinery of ``LoadCellBridges`` and ``StrainGaugePlate``: a seeded
    generator (re-seeded at initialization, so the same seed gives the same numbers), one
    sample at t = 0 and every period after, and two outputs from one discrete state.

    Args:
        input_name, input_size: The physical input port (forces or strains).
        output_name, n: The voltage output port and its channel count.
        bridge_voltages: Maps the input to (noise-free bridge voltages [V] (n), over-range flags (n)).
        channel: The channels' amplifier, noise and ADC.
        period: Sampling period [s].
        noise_seed, stream: Seed the noise generator.
    """

    def __init__(
        self,
        input_name: str,
        input_size: int,
        output_name: str,
        n: int,
        bridge_voltages,
        channel: BridgeChannelConfig,
        period: float,
        noise_seed: int,
        stream: int,
    ):
        super().__init__()
        self.reads_faults_as_nan = True  # a dead channel's reading (``ChannelFault``) is NaN, not a divergence
        check_scalar("period", period, positive=True)
        self._n, self._map, self._channel = int(n), bridge_voltages, channel
        channel.validate()
        for i, fault in enumerate(channel.faults):
            if fault.channel >= self._n:
                raise ConfigError(f"channel.faults[{i}].channel: {fault.channel} is not below the {self._n} channels")
        self._faults = [(f.channel, float(f.time), f.kind) for f in channel.faults]
        self._sigma = channel.noise_sigma(period)
        self._seed = [int(noise_seed), int(stream)]
        self._rng = np.random.default_rng(self._seed)
        self._in = self.DeclareVectorInputPort(input_name, input_size)
        # Two state groups, the outputs themselves: Drake's state output ports (no Python per read).
        self._state = self.DeclareDiscreteState(self._n)
        self._flags = self.DeclareDiscreteState(self._n)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(float(period), 0.0, self._sample)
        self.DeclareStateOutputPort(output_name, self._state)
        self.DeclareStateOutputPort("saturated", self._flags)

    def _initialize(self, context, discrete_state) -> None:
        self._rng = np.random.default_rng(self._seed)
        self._sample(context, discrete_state)

    def _sample(self, context, discrete_state) -> None:
        v_b, over = self._map(self._in.Eval(context))
        noise = self._sigma * self._rng.standard_normal(self._n) if self._sigma > 0 else np.zeros(self._n)
        v, clipped = Digitize(v_b, self._channel, noise)
        if self._faults:
            t = context.get_time()
            for c, t_fault, kind in self._faults:
                if t >= t_fault:
                    if kind == "dead":
                        v[c] = np.nan
                    elif kind == "stuck":
                        v[c] = context.get_discrete_state(self._state).get_value()[c]
                    else:
                        v[c], clipped[c] = self._channel.adc_range / self._channel.amplifier_gain, True
        discrete_state.get_mutable_vector(self._state).SetFromVector(v)
        discrete_state.get_mutable_vector(self._flags).SetFromVector((over | clipped).astype(float))
