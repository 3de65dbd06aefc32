"""Linearize a closed loop at an operating point, with named input and output channels.

Two routes, and every result says which it took (``Linearization.method``):

- ``sampled`` (the default for our discrete loops): the exact Jacobian of one period of
  the diagram's periodic discrete update, taken in AutoDiffXd, so the plant (SAP step),
  the controllers and every sample of delay are linearized together:

      x[k+1] = A x[k] + B u[k],   y[k] = C x[k] + D u[k],   x = all discrete states.

  Drake's ``Linearize`` refuses a diagram with several discrete state groups (ours have
  one per sampled system), hence this route. A diagram that also has continuous state
  (a continuous plant under a sampled controller) is linearized over one period as Drake
  simulates it: at t_k the discrete update x_d⁺ = f(x_c, x_d, u), then the continuous
  flow over [t_k, t_k + h] with x_d⁺ held, integrated in AutoDiffXd by fixed-step RK4
  (``substeps`` per period), so A is the zero-order-hold discretization of the plant
  closed through the controller. x = [x_c; x_d], both taken just before the update.
- ``continuous``: a ``time_step = 0`` build through Drake's ``Linearize``
  (ẋ = A x + B u, y = C x + D u), one call per input port.

Channels are written ``port`` (every element), ``port[i]`` or ``port[i:j]`` with the
exported port names of the diagram; units come from a table per port (the scenario
supplies it, see ``diagrams/analysis/registry.py``).

Examples:
    >>> from basesense.diagrams.scenarios.single_joint import PORT_UNITS, SingleJointOperatingPoint, SingleJointScenario
    >>> from basesense.diagrams.analysis.linearize import LinearizeSampled
    >>> diagram, context = SingleJointOperatingPoint(SingleJointScenario())
    >>> lin = LinearizeSampled(diagram, context, ["desired_state[0]"], ["joint_state[0]"], units=PORT_UNITS)
    >>> lin.stability()["verdict"]
    'stable'
"""

import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.autodiffutils import AutoDiffXd, InitializeAutoDiff
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram_, InputPortSelection, OutputPortSelection
from pydrake.systems.primitives import Linearize as DrakeLinearize
from scipy.io import savemat

#: Eigenvalues this close to the stability boundary are called marginal (|z| = 1 or Re s = 0).
MARGINAL_TOLERANCE = 1e-9


class LinearizationError(RuntimeError):
    """The loop cannot be linearized as asked (names the port, channel or subsystem)."""


@dataclass(frozen=True)
class Channel:
    """One scalar input or output of a linearization.

    Attributes:
        port: Exported port name of the diagram.
        index: Element of that port.
        units: SI units of the element (e.g. "rad", "N·m").
    """

    port: str
    index: int
    units: str

    @property
    def name(self) -> str:
        """``port[index]``."""
        return f"{self.port}[{self.index}]"


_SPEC = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)(?::(\d+))?\])?$")


def ParseChannels(system, specs: list[str], kind: str, *, units: dict | None = None) -> list[Channel]:
    """Reads channel specs (``port``, ``port[i]``, ``port[i:j]``) against a system's ports.

    Args:
        system: The diagram whose exported ports are named.
        specs: Channel specs, in the order wanted.
        kind: "input" or "output".
        units: Port name -> list of per-element unit strings (or one string for all).

    Raises:
        LinearizationError: naming the spec that does not match a port or its size.
    """
    units = units or {}
    has = system.HasInputPort if kind == "input" else system.HasOutputPort
    get = system.GetInputPort if kind == "input" else system.GetOutputPort
    count = system.num_input_ports() if kind == "input" else system.num_output_ports()
    names = [
        (system.get_input_port(i) if kind == "input" else system.get_output_port(i)).get_name() for i in range(count)
    ]
    channels = []
    for spec in specs:
        m = _SPEC.match(spec.strip())
        if not m:
            raise LinearizationError(f"{kind} channel '{spec}': expected port, port[i] or port[i:j]")
        port_name = m.group(1)
        if not has(port_name):
            raise LinearizationError(
                f"{kind} channel '{spec}': no {kind} port '{port_name}' (have: {', '.join(names) or 'none'})"
            )
        port = get(port_name)
        size = port.size()
        if m.group(2) is None:
            indices = range(size)
        elif m.group(3) is None:
            indices = [int(m.group(2))]
        else:
            indices = range(int(m.group(2)), int(m.group(3)))
        port_units = units.get(port_name, "unspecified")
        for i in indices:
            if not 0 <= i < size:
                raise LinearizationError(
                    f"{kind} channel '{spec}': index {i} outside port '{port_name}' of size {size}"
                )
            u = port_units if isinstance(port_units, str) else port_units[i]
            channels.append(Channel(port_name, int(i), u))
    if not channels and specs:
        raise LinearizationError(f"{kind} channels {specs}: select no element")
    return channels


@dataclass
class Linearization:
    """A linear model of a loop at an operating point.

    Attributes:
        A, B, C, D: State-space matrices (discrete-time if ``time_step > 0``).
        time_step: Sampling period [s]; 0 for a continuous-time model.
        method: "sampled" (AutoDiff Jacobian of one period) or "continuous" (Drake Linearize).
        state_names: One name per state.
        inputs, outputs: The channels of B/D columns and C/D rows.
        x0, u0, y0: Operating point (state, input channels, output channels), SI units.
        operating_point: Free-form description (scenario name, config overrides).
        equilibrium_residual: ‖x⁺ - x‖∞ (sampled) or ‖ẋ‖∞ (continuous) at the point; a
            large value means the point is not an equilibrium and the model is a local
            Jacobian only.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    time_step: float
    method: str
    state_names: list[str]
    inputs: list[Channel]
    outputs: list[Channel]
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    operating_point: dict = field(default_factory=dict)
    equilibrium_residual: float = 0.0

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A (z-plane if discrete, s-plane if continuous)."""
        return np.linalg.eigvals(self.A) if self.A.size else np.zeros(0, complex)

    def s_plane_eigenvalues(self) -> np.ndarray:
        """Equivalent continuous eigenvalues s = ln(z)/h [1/s] (z = 0 maps to -inf)."""
        lam = self.eigenvalues().astype(complex)
        if self.time_step == 0:
            return lam
        with np.errstate(divide="ignore"):
            return np.where(np.abs(lam) > 0, np.log(np.where(lam == 0, 1, lam)) / self.time_step, -np.inf)

    def natural_frequencies_hz(self) -> np.ndarray:
        """|s|/(2π) per eigenvalue [Hz] (inf for z = 0, a pure delay)."""
        return np.abs(self.s_plane_eigenvalues()) / (2 * np.pi)

    def damping_ratios(self) -> np.ndarray:
        """-Re(s)/|s| per eigenvalue (1 for z = 0 and for s = 0)."""
        s = self.s_plane_eigenvalues()
        mag = np.abs(s)
        with np.errstate(invalid="ignore", divide="ignore"):
            z = np.where(np.isinf(mag), 1.0, -s.real / np.where(mag == 0, 1, mag))
        return np.where(mag == 0, 1.0, z)

    def stability(self, tol: float = MARGINAL_TOLERANCE) -> dict:
        """Verdict and margin.

        Discrete: spectral radius ρ = max|z|, margin 1 - ρ. Continuous: α = max Re(s),
        margin -α [1/s]. "marginal" when the worst eigenvalue is within ``tol`` of the
        boundary (e.g. a friction anchor or an integrator that holds any offset).
        """
        lam = self.eigenvalues()
        if self.time_step > 0:
            radius = float(np.max(np.abs(lam))) if lam.size else 0.0
            worst, margin, boundary = radius, 1.0 - radius, 1.0
        else:
            worst = float(np.max(lam.real)) if lam.size else -np.inf
            margin, boundary = -worst, 0.0
        if worst > boundary + tol:
            verdict = "unstable"
        elif worst < boundary - tol:
            verdict = "stable"
        else:
            verdict = "marginal"
        return {
            "verdict": verdict,
            "margin": float(margin),
            "criterion": "spectral radius max|z| < 1" if self.time_step > 0 else "max Re(s) < 0",
            "spectral_radius" if self.time_step > 0 else "max_real_part": float(worst),
            "n_unstable": int(np.sum(np.abs(lam) > 1 + tol) if self.time_step > 0 else np.sum(lam.real > tol)),
        }

    def modes_table(self) -> list[dict]:
        """Eigenvalues with natural frequency [Hz] and damping ratio, slowest decay first."""
        lam = self.eigenvalues()
        fn, zeta = self.natural_frequencies_hz(), self.damping_ratios()
        order = np.argsort(-np.abs(lam)) if self.time_step > 0 else np.argsort(-lam.real)
        return [
            {
                "eigenvalue_real": float(lam[i].real),
                "eigenvalue_imag": float(lam[i].imag),
                "natural_frequency_hz": float(fn[i]),
                "damping_ratio": float(zeta[i]),
            }
            for i in order
        ]

    def _fields(self) -> dict:
        return {
            "A": self.A,
            "B": self.B,
            "C": self.C,
            "D": self.D,
            "time_step": float(self.time_step),
            "method": self.method,
            "state_names": np.array(self.state_names, dtype=object),
            "input_names": np.array([c.name for c in self.inputs], dtype=object),
            "input_units": np.array([c.units for c in self.inputs], dtype=object),
            "output_names": np.array([c.name for c in self.outputs], dtype=object),
            "output_units": np.array([c.units for c in self.outputs], dtype=object),
            "x0": self.x0,
            "u0": self.u0,
            "y0": self.y0,
            "eigenvalues": self.eigenvalues(),
            "equilibrium_residual": float(self.equilibrium_residual),
            "operating_point": json.dumps(self.operating_point),
            "description": self.description(),
        }

    def description(self) -> str:
        """One line saying what this model is (written into every exported file)."""
        if self.time_step > 0:
            how = self.operating_point.get("jacobian_method", "autodiff")
            how = "AutoDiff" if how == "autodiff" else "central differences about a moving SAP state"
            return (
                f"discrete-time model, period {self.time_step:g} s: Jacobian ({how}) of one period of the "
                "periodic update (x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k])"
            )
        return "continuous-time model (time_step = 0 build, Drake Linearize): dx/dt = A x + B u, y = C x + D u"

    def to_npz(self, path) -> Path:
        """Writes A, B, C, D, names, units, operating point and eigenvalues to ``.npz``."""
        path = Path(path)
        f = self._fields()
        for k in ("state_names", "input_names", "input_units", "output_names", "output_units"):
            f[k] = np.array(list(f[k]), dtype=str)
        np.savez(path, **f)
        return path

    def to_mat(self, path) -> Path:
        """Writes the same fields to a MATLAB ``.mat`` file (scipy.io.savemat)."""

        path = Path(path)
        f = self._fields()
        f["eigenvalues"] = f["eigenvalues"].reshape(-1, 1)
        savemat(path, f)
        return path

    def to_control(self):
        """A python-control ``StateSpace`` (dt = time_step, or 0) with named signals.

        Needs the optional extra ``pip install basesense[control]``.
        """
        try:
            import control
        except ImportError:
            raise ImportError("to_control needs python-control: pip install 'basesense[control]'") from None
        clean = [re.sub(r"\W", "_", n) for n in self.state_names]
        return control.ss(
            self.A,
            self.B,
            self.C,
            self.D,
            dt=self.time_step or 0,
            inputs=[f"{c.port}_{c.index}" for c in self.inputs],
            outputs=[f"{c.port}_{c.index}" for c in self.outputs],
            states=_unique(clean),
        )

    def frequency_response(self, frequencies_hz: np.ndarray) -> np.ndarray:
        """H(f) = C (zI - A)⁻¹ B + D (z = e^{j2πf h}; s = j2πf if continuous), shape (nf, ny, nu)."""
        out = np.zeros((len(frequencies_hz), len(self.outputs), len(self.inputs)), complex)
        n = self.A.shape[0]
        for k, f in enumerate(frequencies_hz):
            w = 2j * np.pi * f
            z = np.exp(w * self.time_step) if self.time_step > 0 else w
            out[k] = self.C @ np.linalg.solve(z * np.eye(n) - self.A, self.B) + self.D if n else self.D
        return out


def _unique(names: list[str]) -> list[str]:
    seen, out = {}, []
    for n in names:
        k = seen.get(n, 0)
        out.append(n if k == 0 else f"{n}_{k}")
        seen[n] = k + 1
    return out


def LoadNpz(path) -> Linearization:
    """Reads a file written by ``Linearization.to_npz``."""
    f = np.load(path, allow_pickle=False)

    def chans(names, units):
        out = []
        for n, u in zip(f[names], f[units], strict=True):
            m = _SPEC.match(str(n))
            out.append(Channel(m.group(1), int(m.group(2)), str(u)))
        return out

    return Linearization(
        A=f["A"],
        B=f["B"],
        C=f["C"],
        D=f["D"],
        time_step=float(f["time_step"]),
        method=str(f["method"]),
        state_names=[str(s) for s in f["state_names"]],
        inputs=chans("input_names", "input_units"),
        outputs=chans("output_names", "output_units"),
        x0=f["x0"],
        u0=f["u0"],
        y0=f["y0"],
        operating_point=json.loads(str(f["operating_point"])),
        equilibrium_residual=float(f["equilibrium_residual"]),
    )


# --- AutoDiff plumbing -------------------------------------------------------------


def _leaf_context(root, leaf, context):
    return context if leaf is root else leaf.GetMyContextFromRoot(context)


#: Diagrams of either scalar type (a converted loop is a Diagram_[AutoDiffXd]).
_DIAGRAMS = (Diagram_[float], Diagram_[AutoDiffXd])


def _leaf_systems(diagram):
    if not isinstance(diagram, _DIAGRAMS):
        yield diagram
        return
    for s in diagram.GetSystems():
        if isinstance(s, _DIAGRAMS):
            yield from _leaf_systems(s)
        else:
            yield s


def ToAutoDiff(diagram):
    """``diagram.ToAutoDiffXd()``, or an error naming each subsystem that cannot convert."""
    try:
        return diagram.ToAutoDiffXd()
    except BaseException as e:  # pydrake can raise SystemExit from a failed internal check
        if isinstance(e, KeyboardInterrupt):
            raise
        bad = []
        for leaf in _leaf_systems(diagram):
            try:
                ok = leaf.ToAutoDiffXdMaybe() is not None
            except BaseException as inner:
                if isinstance(inner, KeyboardInterrupt):
                    raise
                ok = False
            if not ok:
                bad.append(f"{leaf.GetSystemPathname()} ({type(leaf).__name__})")
        what = ", ".join(bad) if bad else f"unknown subsystem ({e})"
        raise LinearizationError(f"cannot convert to AutoDiffXd: {what}; write it as a TemplateSystem") from None


def StateNames(diagram, context, continuous: bool) -> list[str]:
    """Names of the diagram's continuous or discrete states, in the context's order."""
    names = []
    for leaf in _leaf_systems(diagram):
        path = leaf.GetSystemPathname().lstrip(":").replace("::", "/")
        leaf_ctx = _leaf_context(diagram, leaf, context)
        if continuous:
            n = leaf_ctx.num_continuous_states()
            if n == 0:
                continue
            if isinstance(leaf, MultibodyPlant) and n == leaf.num_multibody_states():
                names += [f"{path}/{s}" for s in leaf.GetStateNames(False)]
            else:
                names += [f"{path}/xc[{i}]" for i in range(n)]
        else:
            for g in range(leaf_ctx.num_discrete_state_groups()):
                n = leaf_ctx.get_discrete_state(g).size()
                if isinstance(leaf, MultibodyPlant) and n == leaf.num_multibody_states():
                    names += [f"{path}/{s}" for s in leaf.GetStateNames(False)]
                else:
                    names += [f"{path}/xd{g}[{i}]" for i in range(n)]
    return names


def _fixed_inputs(diagram, context) -> dict:
    """Values of the diagram's exported input ports that have one in ``context``."""
    values = {}
    for i in range(diagram.num_input_ports()):
        port = diagram.get_input_port(i)
        if port.HasValue(context):
            values[port.get_name()] = np.array(port.Eval(context), dtype=float)
    return values


def _channel_values(diagram, context, channels, kind):
    get = diagram.GetInputPort if kind == "input" else diagram.GetOutputPort
    vals = []
    for c in channels:
        port = get(c.port)
        if kind == "input" and not port.HasValue(context):
            raise LinearizationError(f"input channel '{c.name}': port '{c.port}' has no value at the operating point")
        vals.append(float(port.Eval(context)[c.index]))
    return np.array(vals)


def _discrete_vector(source) -> np.ndarray:
    """All discrete state groups of a Context (or a DiscreteValues) as one vector."""
    if hasattr(source, "num_groups"):
        parts = [source.get_vector(g).CopyToVector() for g in range(source.num_groups())]
    else:
        parts = [source.get_discrete_state(g).CopyToVector() for g in range(source.num_discrete_state_groups())]
    return np.concatenate(parts) if parts else np.zeros(0)


def _set_discrete_vector(context, x, sizes: tuple | None = None) -> None:
    """Sets every discrete state group of ``context`` from one vector; ``sizes`` the groups' sizes where known."""
    if sizes is None:
        sizes = _group_sizes(context)
    k = 0
    for g, n in enumerate(sizes):
        context.SetDiscreteState(g, x[k : k + n])
        k += n


def _group_sizes(context) -> tuple:
    return tuple(context.get_discrete_state(g).size() for g in range(context.num_discrete_state_groups()))


@dataclass(frozen=True)
class _PeriodPlan:
    """What one period map of a system needs to know about its events, found once per linearization (a Diagram's
    event attributes and a context walk cost tens of microseconds a call; a Jacobian takes hundreds of maps).

    ``single_rate``: the system has one unique periodic discrete update; otherwise ``fast`` [s] and ``due`` are
    ``_multirate_schedule``'s and ``leaves`` the leaves with discrete state, in the state's order. ``sizes``: the
    root context's discrete state group sizes."""

    single_rate: bool
    sizes: tuple
    fast: float = 0.0
    due: tuple = ()
    leaves: tuple = ()


def _period_plan(system, ctx) -> _PeriodPlan:
    sizes = _group_sizes(ctx)
    if system.GetUniquePeriodicDiscreteUpdateAttribute() is not None:
        return _PeriodPlan(single_rate=True, sizes=sizes)
    fast, due = _multirate_schedule(system)
    leaves = tuple(
        leaf for leaf in _leaf_systems(system) if _leaf_context(system, leaf, ctx).num_discrete_state_groups()
    )
    return _PeriodPlan(single_rate=False, sizes=sizes, fast=fast, due=tuple(map(tuple, due)), leaves=leaves)


def _periodic_update_period(diagram) -> float:
    """The common update period [s]; a multi-rate diagram gives the slowest (see ``_multirate_schedule``)."""
    attr = diagram.GetUniquePeriodicDiscreteUpdateAttribute()
    if attr is None:
        schedule = _multirate_schedule(diagram)
        return schedule[0] * len(schedule[1])
    if attr.offset_sec() != 0:
        raise LinearizationError(f"sampled linearization: periodic update offset {attr.offset_sec()} s is not 0")
    return float(attr.period_sec())


def _multirate_schedule(diagram):
    """(h_fast, due) for a diagram whose leaves update at integer multiples of the fastest period.

    ``due[j]`` is the list of booleans, per leaf with discrete state (in the order of the
    diagram's discrete state), saying whether it updates at sub-step j of the slow period:
    one slow period is ``len(due)`` fast steps, every leaf firing at sub-step 0.
    """
    context = diagram.CreateDefaultContext()
    periods, names = [], []
    for leaf in _leaf_systems(diagram):
        if not _leaf_context(diagram, leaf, context).num_discrete_state_groups():
            continue
        attr = leaf.GetUniquePeriodicDiscreteUpdateAttribute()
        names.append(leaf.GetSystemPathname())
        if attr is None or attr.offset_sec() != 0:
            raise LinearizationError(
                f"sampled linearization: {leaf.GetSystemPathname()} has no single periodic update at offset 0"
            )
        periods.append(float(attr.period_sec()))
    if not periods:
        raise LinearizationError("sampled linearization: the diagram has no periodic discrete update")
    fast, slow = min(periods), max(periods)
    ratios = [p / fast for p in periods]
    if any(abs(r - round(r)) > 1e-9 * r for r in ratios) or abs(slow / fast - round(slow / fast)) > 1e-9:
        raise LinearizationError(
            "sampled linearization: the discrete update periods are not integer multiples of the fastest "
            f"({', '.join(f'{n}: {p:g} s' for n, p in zip(names, periods, strict=True))})"
        )
    n = round(slow / fast)
    if any(n % round(r) for r in ratios):
        raise LinearizationError("sampled linearization: every update period must divide the slowest one")
    due = [[j % round(r) == 0 for r in ratios] for j in range(n)]
    return fast, due


#: Relative mismatch between the AutoDiff Jacobian and central differences above which
#: the AutoDiff Jacobian is rejected (``jacobian="auto"``).
JACOBIAN_CHECK_TOLERANCE = 1e-6


def LinearizeSampled(
    diagram,
    context,
    inputs: list[str],
    outputs: list[str],
    *,
    units: dict | None = None,
    operating_point: dict | None = None,
    substeps: int = 40,
    jacobian: str = "auto",
    sap_velocity_offset: float | None = None,
    ticks: int | None = None,
) -> Linearization:
    """Exact discrete-time linearization of one period of ``diagram`` at ``context``.

    Args:
        diagram: A Diagram (double) whose discrete updates all share one period, offset 0, or (no
            continuous state) run at integer divisors of the slowest period (one period map = the
            fast sub-steps, each system updating when due).
        context: Its context at the operating point: time, state, parameters and the
            values of its exported input ports (fixed).
        inputs, outputs: Channel specs (``port``, ``port[i]``, ``port[i:j]``).
        units: Port name -> per-element units.
        operating_point: Free-form description stored with the result.
        substeps: RK4 steps per period for the continuous part of a hybrid diagram.
        jacobian: "autodiff", "central_difference", or "auto": AutoDiff, checked against
            central differences along two random directions; if they disagree (relative
            error > JACOBIAN_CHECK_TOLERANCE), or a subsystem cannot be converted to
            AutoDiffXd (named in the note), the central-difference Jacobian is used and
            the result says so. Why: in Drake 1.51 the AutoDiffXd discrete update of a
            SAP plant carries no derivative of its constraint impulses, so the joint-built
            mounts and friction actuators (PD actuators) would look like free joints. In
            the linear regime (no effort limit active, no contact) one SAP step is affine
            in state and input, so central differences are exact up to round-off.
        sap_velocity_offset: The plant velocity displacement of the central differences [m/s, rad/s]
            (``_sap_offset``); None: ``SAP_VELOCITY_OFFSET``. Lower it where a PD actuator with a large
            kd sits near its effort limit (a stuck joint's friction), which the default would saturate.
        ticks: The map of this many consecutive periods of a single-rate diagram without continuous state: for
            a system that acts on a whole multiple of the diagram's tick from inside its tick-rate update
            (``PositionBasedForceControl``'s ``tick``), with ``context`` at the start of its cycle. One
            update period for every system makes simultaneous events simultaneous: separate periods of 4 ms
            and 400 µs fall an ulp apart at 19 % of the 4 ms ticks (10 n · 4e-4 != n · 4e-3 in floating
            point), so the simulator would order them by rounding. None: the least common multiple of the
            leaves' ``TicksPerCycle()`` (the systems that act on a multiple of their tick declare it), else 1.

    Returns:
        Linearization with ``time_step`` = the period [s] (times ``ticks``); ``operating_point`` gains
        ``jacobian_method`` and ``jacobian_check_error``.

    Raises:
        LinearizationError: no or several update periods, a subsystem that cannot be
            converted to AutoDiffXd with ``jacobian="autodiff"`` (named), a bad channel, a
            period map that is not repeatable (noise on).
    """
    if jacobian not in ("auto", "autodiff", "central_difference"):
        raise LinearizationError(f"jacobian: '{jacobian}' is not one of auto, autodiff, central_difference")
    in_ch = ParseChannels(diagram, inputs, "input", units=units)
    out_ch = ParseChannels(diagram, outputs, "output", units=units)
    h = _periodic_update_period(diagram)
    if ticks is None:
        ticks = math.lcm(
            1, *(int(leaf.TicksPerCycle()) for leaf in _leaf_systems(diagram) if hasattr(leaf, "TicksPerCycle"))
        )
    if not (isinstance(ticks, int) and ticks >= 1):
        raise LinearizationError(f"ticks: {ticks!r} must be an integer >= 1")
    if ticks > 1 and (context.num_continuous_states() or diagram.GetUniquePeriodicDiscreteUpdateAttribute() is None):
        raise LinearizationError("ticks > 1 needs a single-rate diagram without continuous state")
    fixed = _fixed_inputs(diagram, context)
    xc0 = context.get_continuous_state_vector().CopyToVector()
    xd0 = _discrete_vector(context)
    nc = xc0.size
    x0 = np.concatenate([xc0, xd0])
    u0 = _channel_values(diagram, context, in_ch, "input")
    nx, nu = x0.size, len(in_ch)
    z0 = np.concatenate([x0, u0])

    work = diagram.CreateDefaultContext()
    work.SetTimeStateAndParametersFrom(context)

    plan = _period_plan(diagram, work)

    def f_double(z):
        xn, y = _period_map(
            diagram, work, context.get_time(), fixed, in_ch, out_ch, z, nc, nx, h, substeps, ticks, plan
        )
        return np.concatenate([xn, y]).astype(float)

    fz0 = f_double(z0)
    if not np.array_equal(fz0, f_double(z0), equal_nan=True):
        raise LinearizationError(
            "sampled linearization: one period from the same state gives different results "
            "(a noise source is on?); switch noise off at the operating point"
        )
    offset = _sap_offset(
        diagram, context, nc, nx + nu, SAP_VELOCITY_OFFSET if sap_velocity_offset is None else sap_velocity_offset
    )
    note = {}
    ad = None
    if jacobian == "auto":
        try:
            ad = ToAutoDiff(diagram)
        except LinearizationError as e:
            jacobian = "central_difference"
            note["jacobian_note"] = f"{e}; central differences used"
    if jacobian in ("auto", "autodiff"):
        ad = ad or ToAutoDiff(diagram)
        ctx = ad.CreateDefaultContext()
        ctx.SetTimeStateAndParametersFrom(context)
        seed = InitializeAutoDiff(z0).ravel()
        xn, y = _period_map(ad, ctx, context.get_time(), fixed, in_ch, out_ch, seed, nc, nx, h, substeps, ticks)
        Jall = _jacobian(np.concatenate([xn, y]), nx + nu)
        method = "autodiff"
        if jacobian == "auto" and nx + nu:
            err = _directional_check(f_double, z0, Jall, offset)
            note["jacobian_check_error"] = err
            if err > JACOBIAN_CHECK_TOLERANCE:
                Jall, method = _central_difference(f_double, z0, offset), "central_difference"
                note["jacobian_note"] = (
                    "AutoDiff Jacobian disagreed with central differences (relative error "
                    f"{err:.2e}; a SAP plant's constraint impulses carry no derivative in "
                    "Drake 1.51); central differences used"
                )
    else:
        Jall, method = _central_difference(f_double, z0, offset), "central_difference"
    note["jacobian_method"] = method
    J, Jy = Jall[:nx], Jall[nx:]
    names = StateNames(diagram, context, True) + StateNames(diagram, context, False)
    if len(names) != nx:
        names = [f"x[{i}]" for i in range(nx)]
    return Linearization(
        A=J[:, :nx],
        B=J[:, nx:],
        C=Jy[:, :nx],
        D=Jy[:, nx:],
        time_step=h * ticks,
        method="sampled",
        state_names=names,
        inputs=in_ch,
        outputs=out_ch,
        x0=x0,
        u0=u0,
        y0=fz0[nx:],
        operating_point={**dict(operating_point or {}), **note},
        equilibrium_residual=float(np.max(np.abs(fz0[:nx] - x0))) if nx else 0.0,
    )


def _period_map(system, ctx, t0, fixed, in_ch, out_ch, z, nc, nx, h, substeps, ticks=1, plan=None):
    """(x[k+1], y[k]) of one period (``ticks`` unique periods) from z = [x_c; x_d; u], on a context of
    ``system``'s scalar type; ``plan``: ``_period_plan(system, ctx)``, found here where not given."""
    if plan is None:
        plan = _period_plan(system, ctx)
    ctx.SetTime(t0)
    _fix_inputs_scalar(system, ctx, fixed, in_ch, z[nx:])
    if nc:
        ctx.SetContinuousState(z[:nc])
    _set_discrete_vector(ctx, z[nc:nx], plan.sizes)
    y = np.array([system.GetOutputPort(c.port).Eval(ctx)[c.index] for c in out_ch], dtype=object)
    if not plan.single_rate:
        if nc:
            raise LinearizationError(
                "sampled linearization: a multi-rate diagram with continuous state is not "
                "supported; make the plant discrete"
            )
        return _multirate_period(system, ctx, t0, z[nc:nx], plan), y
    xd_next = _discrete_vector(system.EvalUniquePeriodicDiscreteUpdate(ctx))
    for j in range(1, ticks):  # the following ticks of the cycle (single rate, no continuous state)
        ctx.SetTime(t0 + j * h)
        _set_discrete_vector(ctx, xd_next, plan.sizes)
        xd_next = _discrete_vector(system.EvalUniquePeriodicDiscreteUpdate(ctx))
    if ticks > 1:
        ctx.SetTime(t0)
    if nc:
        xc_next = _flow_rk4(system, ctx, xd_next, h, substeps)
        ctx.SetTime(t0)
        return np.concatenate([xc_next, xd_next]), y
    return xd_next, y


def _multirate_period(system, ctx, t0, xd, plan: _PeriodPlan):
    """Discrete state after one slow period: fast sub-steps, each leaf updating when it is due."""
    for j, due_now in enumerate(plan.due):
        ctx.SetTime(t0 + j * plan.fast)
        _set_discrete_vector(ctx, xd, plan.sizes)
        parts = []
        for leaf, fire in zip(plan.leaves, due_now, strict=True):
            leaf_ctx = _leaf_context(system, leaf, ctx)
            parts.append(_discrete_vector(leaf.EvalUniquePeriodicDiscreteUpdate(leaf_ctx) if fire else leaf_ctx))
        xd = np.concatenate(parts)
    ctx.SetTime(t0)
    return xd


def _directional_check(f, z0, J, offset) -> float:
    """Largest relative mismatch of J·d against central differences along two random d."""
    rng = np.random.default_rng(0)
    scale = np.maximum(np.abs(z0), 1e-3)
    bases = [z0] if not np.any(offset) else [z0 + offset, z0 - offset]
    worst = 0.0
    for _ in range(2):
        d = rng.standard_normal(z0.size) * scale
        eps = 1e-6
        fd = sum((f(b + eps * d) - f(b - eps * d)) / (2 * eps) for b in bases) / len(bases)
        ad = J @ d
        worst = max(worst, float(np.max(np.abs(fd - ad)) / max(np.max(np.abs(fd)), 1e-300)))
    return worst


def _central_difference(f, z0, offset=None) -> np.ndarray:
    """Jacobian of f at z0 by central differences, step 1e-6·max(|z_i|, 1e-3) per column.

    With ``offset`` (a displacement of the plant velocities, see ``_sap_offset``) the
    differences are taken about z0 + offset and z0 - offset and averaged: exact for an
    affine map, and second-order accurate otherwise.
    """
    if offset is None or not np.any(offset):
        bases = [z0]
    else:
        bases = [z0 + offset, z0 - offset]
    total = None
    for b in bases:
        cols = []
        for i in range(z0.size):
            dz = 1e-6 * max(abs(z0[i]), 1e-3)
            e = np.zeros(z0.size)
            e[i] = dz
            cols.append((f(b + e) - f(b - e)) / (2 * dz))
        J = np.column_stack(cols) if cols else np.zeros((f(z0).size, 0))
        total = J if total is None else total + J
    return total / len(bases)


#: Plant velocity displacement [m/s, rad/s] for the central differences of a SAP plant.
SAP_VELOCITY_OFFSET = 1e-3


def _sap_offset(diagram, context, nc: int, n: int, velocity: float = SAP_VELOCITY_OFFSET) -> np.ndarray:
    """Displacement of the discrete plants' velocities within z = [x_c; x_d; u].

    SAP stops iterating when its initial guess (the current velocities) already meets
    its relative tolerance. At a rest equilibrium that guess is exact, so a perturbation
    smaller than the tolerance returns an unchanged step and a central difference reads
    zero (seen in drake 1.51: every PD loop looked marginal). About a state moving at
    ±SAP_VELOCITY_OFFSET the solver takes a Newton step, which is exact in the linear
    regime, and the average of the two sides cancels the first-order effect of the offset.
    """
    offset = np.zeros(n)
    k = nc
    for leaf in _leaf_systems(diagram):
        leaf_ctx = _leaf_context(diagram, leaf, context)
        for g in range(leaf_ctx.num_discrete_state_groups()):
            size = leaf_ctx.get_discrete_state(g).size()
            if isinstance(leaf, MultibodyPlant) and leaf.time_step() > 0 and size == leaf.num_multibody_states():
                nq = leaf.num_positions()
                offset[k + nq : k + size] = velocity
            k += size
    return offset


def _jacobian(values: np.ndarray, n: int) -> np.ndarray:
    if values.size == 0:
        return np.zeros((0, n))
    J = np.zeros((values.size, n))
    for i, v in enumerate(values):
        d = v.derivatives()
        J[i, : d.size] = d
    return J


def _fix_inputs_scalar(system, ctx, fixed: dict, channels: list[Channel], values) -> None:
    """Fixes every exported input: operating values, with ``values`` on the chosen channels."""
    is_ad = "AutoDiffXd" in type(ctx).__name__
    wrap = (lambda v: AutoDiffXd(float(v))) if is_ad else float
    arrays = {name: np.array([wrap(v) for v in val], dtype=object if is_ad else float) for name, val in fixed.items()}
    for c, v in zip(channels, values, strict=True):
        arrays[c.port][c.index] = v
    for name, val in arrays.items():
        system.GetInputPort(name).FixValue(ctx, val)


def _flow_rk4(ad, ctx, xd_held, h: float, substeps: int) -> np.ndarray:
    """Continuous state after [t, t + h] with the discrete state held at ``xd_held`` (RK4)."""
    _set_discrete_vector(ctx, xd_held)
    t0 = ctx.get_time()
    x = np.array(ctx.get_continuous_state_vector().CopyToVector(), dtype=object)
    dt = h / substeps

    def f(t, xc):
        ctx.SetTime(t)
        ctx.SetContinuousState(xc)
        return np.array(ad.EvalTimeDerivatives(ctx).CopyToVector(), dtype=object)

    for k in range(substeps):
        t = t0 + k * dt
        k1 = f(t, x)
        k2 = f(t + dt / 2, x + dt / 2 * k1)
        k3 = f(t + dt / 2, x + dt / 2 * k2)
        k4 = f(t + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def LinearizeContinuous(
    diagram,
    context,
    inputs: list[str],
    outputs: list[str],
    *,
    units: dict | None = None,
    operating_point: dict | None = None,
) -> Linearization:
    """Continuous-time linearization of a ``time_step = 0`` build through Drake's ``Linearize``.

    Args and Raises: as ``LinearizeSampled``; the diagram must have no discrete state.
    """
    in_ch = ParseChannels(diagram, inputs, "input", units=units)
    out_ch = ParseChannels(diagram, outputs, "output", units=units)
    if context.num_discrete_state_groups() and _discrete_vector(context).size:
        raise LinearizationError(
            "continuous linearization: the diagram has discrete state; build it with "
            "time_step = 0 and continuous controllers"
        )
    ToAutoDiff(diagram)  # names a non-convertible subsystem before Drake does
    in_ports = sorted({c.port for c in in_ch}, key=lambda p: diagram.GetInputPort(p).get_index())
    out_ports = sorted({c.port for c in out_ch}, key=lambda p: diagram.GetOutputPort(p).get_index())
    nx = context.num_continuous_states()
    B = np.zeros((nx, len(in_ch)))
    C = np.zeros((len(out_ch), nx))
    D = np.zeros((len(out_ch), len(in_ch)))
    A = None
    for ip in in_ports or [None]:
        for op in out_ports or [None]:
            try:
                sys = DrakeLinearize(
                    diagram,
                    context,
                    input_port_index=diagram.GetInputPort(ip).get_index() if ip else InputPortSelection.kNoInput,
                    output_port_index=diagram.GetOutputPort(op).get_index() if op else OutputPortSelection.kNoOutput,
                    equilibrium_check_tolerance=np.inf,  # the residual is reported instead
                )
            except BaseException as e:
                if isinstance(e, KeyboardInterrupt):
                    raise
                raise LinearizationError(f"Drake Linearize failed: {e}") from None
            A = sys.A()
            for j, c in enumerate(in_ch):
                if c.port == ip:
                    B[:, j] = sys.B()[:, c.index]
            for i, c in enumerate(out_ch):
                if c.port == op:
                    C[i, :] = sys.C()[c.index, :]
                    for j, cj in enumerate(in_ch):
                        if cj.port == ip:
                            D[i, j] = sys.D()[c.index, cj.index]
    xdot = diagram.EvalTimeDerivatives(context).CopyToVector()
    y0 = np.array([diagram.GetOutputPort(c.port).Eval(context)[c.index] for c in out_ch])
    return Linearization(
        A=np.asarray(A),
        B=B,
        C=C,
        D=D,
        time_step=0.0,
        method="continuous",
        state_names=StateNames(diagram, context, True) or [f"x[{i}]" for i in range(nx)],
        inputs=in_ch,
        outputs=out_ch,
        x0=context.get_continuous_state_vector().CopyToVector(),
        u0=_channel_values(diagram, context, in_ch, "input"),
        y0=y0,
        operating_point=dict(operating_point or {}),
        equilibrium_residual=float(np.max(np.abs(xdot))) if xdot.size else 0.0,
    )


def RefineFixedPoint(diagram, context, max_iterations: int = 8, *, tolerance: float = 1e-12) -> float:
    """Moves ``context``'s state onto a fixed point of one period of the discrete update.

    Newton's method on F(x) - x = 0 with the central-difference Jacobian A of the period
    map and a least-squares step (so neutral directions with |z| = 1 exactly, e.g.
    friction anchors, are left where they are). It converges whether or not the loop is
    stable, which a settling simulation cannot. Inputs stay as fixed in ``context``.

    Args:
        diagram, context: As for ``LinearizeSampled``; ``context`` is modified.
        max_iterations: Newton steps at most.
        tolerance: Stop when ‖F(x) - x‖∞ falls below this (SI units of the states).

    Returns:
        The final residual ‖F(x) - x‖∞.
    """
    h = _periodic_update_period(diagram)
    fixed = _fixed_inputs(diagram, context)
    nc = context.num_continuous_states()
    work = diagram.CreateDefaultContext()
    work.SetTimeStateAndParametersFrom(context)
    plan = _period_plan(diagram, work)
    x = np.concatenate([context.get_continuous_state_vector().CopyToVector(), _discrete_vector(context)])
    nx = x.size

    def F(z):
        xn, _ = _period_map(diagram, work, context.get_time(), fixed, [], [], z, nc, nx, h, 40, plan=plan)
        return np.asarray(xn, dtype=float)

    offset = _sap_offset(diagram, context, nc, nx)
    residual = float(np.max(np.abs(F(x) - x))) if nx else 0.0
    for _ in range(max_iterations):
        if residual < tolerance:
            break
        A = _central_difference(F, x, offset)
        M, r = A - np.eye(nx), F(x) - x
        # Equilibrate rows and columns (Ruiz): position rows are O(h²k/m) against
        # velocity rows O(1), and unscaled least squares amplifies round-off by 1/σ_min.
        dr, dc = np.ones(nx), np.ones(nx)
        for _ in range(20):
            S = dr[:, None] * M * dc[None, :]
            rmax, cmax = np.max(np.abs(S), axis=1), np.max(np.abs(S), axis=0)
            dr /= np.sqrt(np.where(rmax > 0, rmax, 1.0))
            dc /= np.sqrt(np.where(cmax > 0, cmax, 1.0))
        S = dr[:, None] * M * dc[None, :]
        step = dc * np.linalg.lstsq(S, -dr * r, rcond=1e-12)[0]
        trial = x + step
        new_residual = float(np.max(np.abs(F(trial) - trial)))
        if new_residual >= residual:
            break
        x, residual = trial, new_residual
    if nc:
        context.SetContinuousState(x[:nc])
    _set_discrete_vector(context, x[nc:])
    return residual
