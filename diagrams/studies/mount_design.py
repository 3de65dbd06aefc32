"""One base-sensor design scored for an arm: strength, stiffness, modes, TCP deflection, sensitivity, noise floor,
the EE estimate's error in the insertion and on a dynamic motion with and without a notch at the base's mode.

The figures of one design (``MountDesignConfig``: an arm, a mount of any family with its sensor's electronics), the
scenario ``mount_design`` that ``basesense design`` (``diagrams/studies/design_study.py``) sweeps over a family's
geometry. Gattringer et al. 2021 §3.2 chose the plate's thickness from two FE runs of three static load cases and
left "the optimization of the mechanical layout" to future work; these are the figures such a choice weighs:

- strength: the peak stress under the load cases against the material's yield with a safety factor (the plate:
  von Mises at the spokes' ends, ``plants/mount_strength.py``), or the cells' peak load against their rating;
- stiffness: the mount's six stiffnesses at its elastic centre (diagonal by construction);
- modes: the lowest natural frequency of the arm held rigid on the mount (``MountModes``) at the working poses: the
  task's pose (the insertion's start with its tool where the arm reaches the bore, else the profile's home) and the
  arm stretched out (the pose of the largest gravity moment at the base over joints 2 and 3, Gattringer's load case
  2);
- the TCP's static deflection: at the stretched pose, the mount's deflection under the arm's weight moved to the TCP
  (u + θ × r, small angles); at the task's pose, the lateral compliance the mount adds at the TCP;
- sensitivity: the sensor's output per kN·m of base moment and per kN of vertical force [µV/V] (the bridges'
  output ratio), and the gauge's strain under the load cases against its range;
- noise floor: the bridge channels' reading noise (``BridgeChannelConfig.reading_sigma``: the electronics' noise
  density over the sampling bandwidth and the ADC's quantization) through the sensor's inverse (the plate's exact
  model calibration, the cells' Θ1) to the reduced base wrench, per sample, and as the lateral EE force it
  equals at the task's TCP height after a first-order low-pass at ``noise_bandwidth_hz`` (noise bandwidth πB/2);
- the insertion (the TX90L's tool-change cell): one cycle of the tool change's subtask 6 at ``insertion_dx`` with
  admittance from this sensor, its estimate against the true contact force (``EstimateErrorReport``);
- a dynamic motion: the estimation scenario's ``fast`` motion (every joint 0.2 rad at 0.8 Hz) with the dynamic
  compensation, the EE force error unfiltered and through a notch at the base's lowest mode at that pose.

Optional, because each costs minutes a design (``calibration``, ``envelope``): the calibration's held-out errors on
the reduced grid and the lateral insertion envelope, each run in the design's own worker (the ``serial`` executor:
a sweep's worker cannot start a pool of its own). The BSC integral-gain limit is not among them: BSC needs the full
base wrench, which neither the plate nor the cells measure.

Families without a strength or noise model here (the force plate) report NaN for those figures.

Examples:
    >>> from basesense.diagrams.studies.mount_design import MountDesignConfig, ScoreDesign
    >>> figures = ScoreDesign(MountDesignConfig(insertion=False, dynamic=False))
    >>> 5.0 < figures["lowest_mode_hz"] < 15.0
    True
"""

import copy
import dataclasses
import functools
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from basesense.diagrams.analysis.registry import ScenarioSpec
from basesense.diagrams.analysis.sweep import SweepExecution
from basesense.diagrams.scenarios.estimation import EstimationScenario, RunEstimation
from basesense.diagrams.scenarios.insertion import ControllerModel, InsertionScenario, InsertionStartPose, RunInsertion
from basesense.diagrams.studies.calibration_run import CalibrationRunConfig, RunCalibration
from basesense.diagrams.studies.insertion_envelope import EnvelopeStudyConfig, RunEnvelopeStudy
from basesense.plants.arm_profile import LoadArm
from basesense.plants.mount_load_cells import LoadCellMountConfig
from basesense.plants.mount_modes import MountModes
from basesense.plants.mount_spoke_plate import SpokePlateMountConfig
from basesense.plants.mount_strength import LOAD_CASES, LoadCase, LoadCellLoads, SpokePlateStress
from basesense.plants.mounts import MOUNT_TYPES, MountConfig
from basesense.plants.station import StationConfig
from basesense.plants.validation import ConfigError, KindShorthand, check_scalar, field_prefix, show
from basesense.systems.arm_model import ArmModel
from basesense.systems.base_sensors import SOURCE_TYPES, CheckSourceFitsMount, SensorFor, WrenchSourceConfig
from basesense.systems.strain_gauge_plate import PlateModelCalibration
from basesense.systems.wrench_sources import SpokePlateSource

#: Yield strength of S355 structural steel (EN 10025-2, nominal thickness ≤ 16 mm) [Pa]: a laser-cut plate's usual
#: grade [EST: the paper names steel, not its grade].
S355_YIELD = 355e6
#: The estimation scenario's pose for the TX90L (``diagrams/scenarios/estimation.py``) [rad].
TX90L_DYNAMIC_POSE = [0.3, 0.5, 0.4, 0.2, 0.6, 0.1]


def _default_cases() -> list[LoadCase]:
    return [copy.copy(c) for c in LOAD_CASES]


@dataclass
class MountDesignConfig(KindShorthand):
    """One design and how it is scored.

    Attributes:
        arm: A built-in arm or a profile's path.
        mount: The base (a mount config of ``plants/mounts.py``; a kind's name is shorthand for it at its defaults).
        sensor: Its wrench source with the electronics' settings (the mount's own kind: ``spoke_plate``'s gauge
            factor and excitation are ``sensor.bridges.gauge_factor`` and ``sensor.bridges.supply_voltage``).
        load_cases: The static design loads (``LoadCase``: Gattringer's Table 2 by default).
        yield_strength: The plate material's yield strength [Pa] (S355 [EST]).
        safety_factor: The least yield over peak stress a plate must keep [-] (1.5 [EST]: a static machine part
            whose loads already carry the paper's margin).
        stress_concentration: K_t at the spokes' narrowing [-] (1: the beam's nominal stress; the outline's
            fillets are not modelled).
        footprint_radius: The radius the arm's base offers the plate, hub, spokes and ring [m], [EST].
        ring_width: The plate's outer ring, bolted to the floor [m], [EST].
        noise_bandwidth_hz: The estimate's low-pass for the noise floor [Hz] (at most the Nyquist frequency).
        insertion: Run one insertion cycle in the tool-change cell (laid out for the TX90L: another arm must reach
            its bore, from its profile's home pose).
        insertion_dx: Its tool misalignment in the gripper, TCP x [m] (at most 2 mm).
        dynamic: Run the dynamic motion with and without the notch (sensors with a noise-free offline reading).
        notch_quality: The notch's Q [-] (``systems/notch_filter.py``).
        calibration: Also run the sensor's calibration on the reduced grid (``calibrate --short``: minutes a design)
            for its held-out errors (sensors with an identification here, at their family's default electronics).
        envelope: Also find the lateral insertion envelope (insertion cycles, the ideal chain, 2 cycles a magnitude,
            bisection to 20 %: a minute or two a design).
    """

    KIND_FIELDS: ClassVar[dict] = {"mount": MOUNT_TYPES, "sensor": SOURCE_TYPES}
    arm: str = "tx90l"
    mount: MountConfig = field(default_factory=SpokePlateMountConfig)
    sensor: WrenchSourceConfig = field(default_factory=SpokePlateSource)
    load_cases: list[LoadCase] = field(default_factory=_default_cases)
    yield_strength: float = S355_YIELD
    safety_factor: float = 1.5
    stress_concentration: float = 1.0
    footprint_radius: float = 0.30
    ring_width: float = 0.04
    noise_bandwidth_hz: float = 10.0
    insertion: bool = True
    insertion_dx: float = 5e-4
    dynamic: bool = True
    notch_quality: float = 1.0
    calibration: bool = False
    envelope: bool = False

    def validate(self) -> None:
        """Raises ConfigError naming the first bad field."""
        LoadArm(self.arm)
        with field_prefix("mount."):
            self.mount.validate()
        if not self.mount.COMPLIANT:
            raise ConfigError(f"mount: the {self.mount.KIND} mount is rigid: it has no design to score")
        CheckSourceFitsMount(self.sensor, self.mount, field="sensor")
        with field_prefix("sensor."):
            self.sensor.validate()
        for i, case in enumerate(self.load_cases):
            case.validate(f"load_cases[{i}].")
        for name in ("yield_strength", "footprint_radius", "ring_width", "notch_quality"):
            check_scalar(name, getattr(self, name), positive=True)
        for name in ("safety_factor", "stress_concentration"):
            if check_scalar(name, getattr(self, name)) < 1.0:
                raise ConfigError(f"{name}: {show(getattr(self, name))} must be >= 1")
        nyquist = 0.5 / StationConfig().time_step
        if check_scalar("noise_bandwidth_hz", self.noise_bandwidth_hz, positive=True) > nyquist:
            raise ConfigError(
                f"noise_bandwidth_hz: {show(self.noise_bandwidth_hz)} is above Nyquist, {show(nyquist)} Hz"
            )
        if check_scalar("insertion_dx", self.insertion_dx, nonnegative=True) > 2e-3:
            raise ConfigError(f"insertion_dx: {show(self.insertion_dx)} m is beyond 2 mm (the envelope's outer end)")
        if self.insertion:
            with field_prefix("insertion."):
                self.insertion_scenario().validate()
            try:
                InsertionStartPose(self.insertion_scenario())
            except RuntimeError:
                raise ConfigError(
                    f"insertion: the tool-change cell's bore is out of {self.arm}'s reach; set insertion false"
                ) from None
        if isinstance(self.mount, SpokePlateMountConfig):
            outer = round(self.mount.hub_radius + self.mount.spoke_length + self.ring_width, 9)
            chord = round(2 * self.mount.hub_radius * np.sin(np.pi / 4), 9)
            if outer > self.footprint_radius:
                raise ConfigError(
                    f"mount.spoke_length: {show(self.mount.spoke_length)} m makes the plate {show(outer)} m in "
                    f"radius (hub_radius + spoke_length + ring_width), beyond footprint_radius "
                    f"{show(self.footprint_radius)} m",
                    field="mount.spoke_length",
                )
            if self.mount.spoke_width > chord:
                raise ConfigError(
                    f"mount.spoke_width: {show(self.mount.spoke_width)} m is wider than the hub's quarter chord "
                    f"(√2 hub_radius = {show(chord)} m): neighbouring spokes would meet",
                    field="mount.spoke_width",
                )

    def insertion_scenario(self) -> InsertionScenario:
        """The insertion cycle this design runs: subtask 6 at ``insertion_dx``, admittance from this sensor."""
        s = InsertionScenario(sensor=copy.deepcopy(self.sensor), dx=self.insertion_dx)
        s.station.use_arm(self.arm)
        s.station.mount = copy.deepcopy(self.mount)
        return s


#: The figures (the sweep's columns) and their units.
FIGURES = {
    "strength_factor": "-",
    "strength_ok": "-",
    "peak_stress_MPa": "MPa",
    "peak_cell_load_N": "N",
    "least_cell_load_N": "N",
    "k_x": "N/m",
    "k_y": "N/m",
    "k_z": "N/m",
    "k_rx": "N·m/rad",
    "k_ry": "N·m/rad",
    "k_rz": "N·m/rad",
    "lowest_mode_hz": "Hz",
    "lowest_mode_task_hz": "Hz",
    "lowest_mode_stretched_hz": "Hz",
    "tcp_sag_stretched_mm": "mm",
    "tcp_lateral_compliance_um_per_N": "µm/N",
    "output_per_kNm_uV_per_V": "µV/V",
    "output_per_kN_uV_per_V": "µV/V",
    "peak_gauge_strain_ue": "µε",
    "noise_f_z_N": "N",
    "noise_M_Nm": "N·m",
    "ee_force_floor_N": "N",
    "insertion_success": "-",
    "insertion_max_lateral_force_N": "N",
    "insertion_estimate_error_rms_N": "N",
    "insertion_estimate_error_max_N": "N",
    "dynamic_error_std_N": "N",
    "dynamic_error_std_notched_N": "N",
    "notch_frequency_hz": "Hz",
    "calibration_f_z_rms_N": "N",
    "calibration_M_rms_Nm": "N·m",
    "envelope_lateral_mm": "mm",
}
NAN = float("nan")


@functools.lru_cache(maxsize=8)
def StretchedPose(arm: str) -> tuple[float, ...]:
    """The pose of the largest gravity moment at the base [rad]: joints 2 and 3 over a 31 x 31 grid of their
    limits (±π where unlimited), the others at zero (Gattringer's load case 2: the arm stretched out)."""
    model, spec = ArmModel(arm), LoadArm(arm).spec
    best, pose = -1.0, None
    grids = [np.linspace(max(j.lower, -np.pi), min(j.upper, np.pi), 31) for j in spec.joints[1:3]]
    for q2 in grids[0]:
        for q3 in grids[1]:
            q = np.zeros(6)
            q[1], q[2] = q2, q3
            w = model.base_wrench(q)
            moment = float(np.hypot(w[0], w[1]))
            if moment > best:
                best, pose = moment, q
    return tuple(float(x) for x in pose)


def TaskPose(config: MountDesignConfig) -> tuple[np.ndarray, float]:
    """(the task's pose [rad], the tool mass it holds [kg]): the insertion's start with its tool where the arm
    reaches the tool-change cell's bore (whether or not ``insertion`` runs the cycle), else the profile's home pose
    (or zeros) without a tool."""
    s = config.insertion_scenario()
    try:
        s.validate()
        return InsertionStartPose(s), s.toolholder.tool_mass
    except (ConfigError, RuntimeError):  # a hydraulic arm, or the bore out of reach: the arm's own home
        station = StationConfig()
        station.use_arm(config.arm)
        return np.asarray(station.q0, float), 0.0


def _strength(config: MountDesignConfig) -> dict:
    mount, cases = config.mount, tuple(config.load_cases)
    if isinstance(mount, SpokePlateMountConfig):
        stress = SpokePlateStress(mount, cases, config.stress_concentration)
        factor = config.yield_strength / stress.peak_von_mises
        return {
            "strength_factor": factor,
            "strength_ok": float(factor >= config.safety_factor),
            "peak_stress_MPa": stress.peak_von_mises / 1e6,
        }
    if isinstance(mount, LoadCellMountConfig):
        loads = LoadCellLoads(mount, cases)
        factor = 1.0 / loads.rating_fraction
        return {
            "strength_factor": factor,
            "strength_ok": float(factor >= 1.0),
            "peak_cell_load_N": loads.peak_compression,
            "least_cell_load_N": loads.least_compression,
        }
    return {}


def _sensitivity(config: MountDesignConfig, period: float, height: float) -> dict:
    """Output per load, the gauges' peak strain and the noise floor (module docstring)."""
    mount, bridges = config.mount, config.sensor.bridges if hasattr(config.sensor, "bridges") else None
    if isinstance(mount, SpokePlateMountConfig):
        K_inv = np.linalg.inv(mount.hub_stiffness_matrix())
        strains = mount.gauge_strain_matrix() @ K_inv  # 8 x 6 on the load at Co (f, M)
        ratio = bridges.gauge_factor / 4 * (strains[0::2] - strains[1::2])  # the half bridges [V/V per N, N·m]
        per_moment, per_force = np.max(np.abs(ratio[:, 3])), np.max(np.abs(ratio[:, 2]))
        peak = max(
            float(np.max(np.abs(strains @ np.r_[w[:3], w[3:] - np.cross(mount.p_BoCo_B(), w[:3])])))
            for case in config.load_cases
            for w in case.wrenches_Bo_B()
        )
        inverse = PlateModelCalibration(mount, bridges)["S_m"]  # (f_Bz, M_Bx, M_By) per bridge volt
        out = {"peak_gauge_strain_ue": peak * 1e6}
    elif isinstance(mount, LoadCellMountConfig):
        theta_inv = np.linalg.inv(mount.theta1())  # cell forces per (f_Bz, M_Bx, M_By)
        per_cell = bridges.sensitivity / bridges.rated_force  # V/V per N
        per_moment = per_cell * np.max(np.abs(theta_inv[:, 1]))
        per_force = per_cell * np.max(np.abs(theta_inv[:, 0]))
        inverse = mount.theta1() / bridges.volts_per_newton()
        out = {}
    else:
        return {}
    sigma_v = bridges.channel.reading_sigma(period)
    sigma = np.sqrt(np.sum(inverse**2, axis=1)) * sigma_v  # (f_Bz, M_Bx, M_By) per sample
    band = np.sqrt(np.pi * config.noise_bandwidth_hz * period)  # a first-order low-pass's noise bandwidth πB/2
    return {
        **out,
        "output_per_kNm_uV_per_V": per_moment * 1e3 * 1e6,
        "output_per_kN_uV_per_V": per_force * 1e3 * 1e6,
        "noise_f_z_N": float(sigma[0]),
        "noise_M_Nm": float(max(sigma[1], sigma[2])),
        "ee_force_floor_N": float(max(sigma[1], sigma[2]) * band / height),
    }


def _tcp_shift(x: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The TCP's displacement [m] for a mount deflection x (u [m], θ [rad]) and the TCP at r from Co [m]."""
    return x[:3] + np.cross(x[3:], r)


def _insertion(config: MountDesignConfig) -> dict:
    m = RunInsertion(config.insertion_scenario()).metrics  # a divergence is raised: the sweep records it
    return {
        "insertion_success": float(m["success"]),
        "insertion_max_lateral_force_N": m["max_lateral_force_N"],
        "insertion_estimate_error_rms_N": m["estimate_lateral_error_rms_N"],
        "insertion_estimate_error_max_N": m["estimate_lateral_error_max_N"],
    }


def _dynamic(config: MountDesignConfig) -> dict:
    station = StationConfig(arm="tx90l", mount=copy.deepcopy(config.mount), q0=list(TX90L_DYNAMIC_POSE))
    station.use_arm(config.arm)
    scenario = EstimationScenario(station=station, motion="fast", notch_quality=config.notch_quality)
    m = RunEstimation(scenario).metrics
    errors = m["models"]["dynamic"]
    return {
        "dynamic_error_std_N": max(errors["ee_force_error_std_unfiltered_N"]),
        "dynamic_error_std_notched_N": max(errors["ee_force_error_std_notched_N"]),
        "notch_frequency_hz": m["notch_frequency_hz"],
    }


def _calibration(config: MountDesignConfig, folder: Path) -> dict:
    run = CalibrationRunConfig(
        sensor=config.mount.KIND, mount=copy.deepcopy(config.mount), short=True, execution=SweepExecution("serial")
    )
    errors = RunCalibration(run, folder, progress=False)["validation"]["rms_error"]
    return {"calibration_f_z_rms_N": errors["f_Bz"], "calibration_M_rms_Nm": max(errors["M_Bx"], errors["M_By"])}


def _envelope(config: MountDesignConfig, folder: Path) -> dict:
    mount = config.mount
    study = EnvelopeStudyConfig(
        sensors=[config.sensor.KIND],
        axes=["lateral"],
        samples=2,
        cycle="insertion",
        chain="ideal",
        rel_tol=0.2,
        overrides=[f"station.mount.{f.name}={getattr(mount, f.name)!r}" for f in dataclasses.fields(mount)],
        execution=SweepExecution("serial"),
    )
    found = RunEnvelopeStudy(study, folder)
    return {"envelope_lateral_mm": 1e3 * found[f"{config.sensor.KIND}/lateral"]["envelope"]}


def ScoreDesign(config: MountDesignConfig) -> dict:
    """The design's figures (``FIGURES``, SI units as named; NaN where the family has no model for one).

    Raises:
        ConfigError: a bad config (before anything runs).
        DivergenceError: the insertion or the dynamic motion diverged (the sweep records the design as unstable).
    """
    config.validate()
    figures = dict.fromkeys(FIGURES, NAN)
    mount = config.mount
    k = mount.stiffness()
    figures.update(zip(("k_x", "k_y", "k_z", "k_rx", "k_ry", "k_rz"), [*k.translational, *k.rotational], strict=True))
    figures.update(_strength(config))
    q_task, tool_mass = TaskPose(config)
    q_stretched = np.array(StretchedPose(config.arm))
    task = MountModes(config.arm, mount, q_task, tool_mass)
    stretched = MountModes(config.arm, mount, q_stretched)
    figures["lowest_mode_task_hz"] = task.lowest_frequency_hz()
    figures["lowest_mode_stretched_hz"] = stretched.lowest_frequency_hz()
    figures["lowest_mode_hz"] = min(figures["lowest_mode_task_hz"], figures["lowest_mode_stretched_hz"])
    model = ControllerModel(config.insertion_scenario()) if tool_mass > 0 else ArmModel(config.arm)
    p_Co = mount.p_BoCo_B()
    model.set_q(q_stretched)
    figures["tcp_sag_stretched_mm"] = 1e3 * float(
        np.linalg.norm(_tcp_shift(stretched.equilibrium, model.p_BoEo() - p_Co))
    )
    model.set_q(q_task)
    r = model.p_BoEo() - p_Co
    k_diag = np.r_[k.translational, k.rotational]
    lateral = []
    for axis in (0, 1):  # a unit lateral force at the TCP: the wrench at Co [f; r × f], the deflection, the TCP's
        f = np.eye(3)[axis]
        lateral.append(_tcp_shift(np.r_[f, np.cross(r, f)] / k_diag, r)[axis])
    figures["tcp_lateral_compliance_um_per_N"] = 1e6 * max(lateral)
    height = float(model.p_BoEo()[2] - SensorFor(mount).sensing_point(mount)[2])
    figures.update(_sensitivity(config, StationConfig().time_step, height))
    if config.insertion:
        figures.update(_insertion(config))
    if config.dynamic and SensorFor(mount).offline_reading:
        figures.update(_dynamic(config))
    with tempfile.TemporaryDirectory(prefix="basesense-design-") as folder:
        if config.calibration and SensorFor(mount).calibration is not None:
            figures.update(_calibration(config, Path(folder) / "calibration"))
        if config.envelope:
            figures.update(_envelope(config, Path(folder) / "envelope"))
    return {name: float(value) for name, value in figures.items()}


SPEC = ScenarioSpec(
    name="mount_design",
    description="one base-sensor design scored for an arm: strength, stiffness, modes, deflection, noise floor, "
    "the estimate's error in the insertion and on a dynamic motion (with a notch)",
    config_type=MountDesignConfig,
    run=ScoreDesign,
    operating_point=None,
    units={},
    metrics=tuple(FIGURES),
    seed_fields=("sensor.bridges.noise_seed",),
    metric_units={name: unit for name, unit in FIGURES.items() if unit not in ("-",)},
)
