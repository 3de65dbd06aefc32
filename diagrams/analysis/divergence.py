"""Reporting a diverging simulation as such: which signal, at what time.

Examples:
    >>> import numpy as np
    >>> from basesense.diagrams.analysis.divergence import CheckFinite
    >>> CheckFinite("joint_state", np.array([0.0, 1.0]), np.zeros((2, 2)))
"""

import numpy as np
from pydrake.systems.framework import EventStatus

from basesense.diagrams.analysis.linearize import StateNames, _leaf_systems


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


class DivergenceMonitor:
    """A ``Simulator`` monitor that stops a run whose state leaves its range or turns non-finite.

    Every ``check_every`` steps it looks at every continuous and discrete state; the
    first element that is NaN/inf or exceeds ``limit`` in magnitude ends the run, and
    ``raise_if_diverged`` then raises DivergenceError naming that state and the time.

    Args:
        simulator: The Simulator to watch (its monitor is replaced).
        diagram: The simulated diagram (to name the state).
        limit: Largest admissible |state| element [SI units of the state].
        check_every: Check every this many steps (a Python callback costs ~10 µs, and the monitor is
            called on every step to count them).
        check_period: Instead, check every this much simulated time [s]: ``AdvanceChecked`` then advances
            in chunks of it and checks between them, with no call per step (what the long loops use).
        watch: Optional extra signals, name -> (output port of ``diagram``, slice of its
            elements, limit): e.g. joint speeds, which saturating drives keep bounded
            long before the state norm would grow.

    Examples:
        >>> from basesense.diagrams.scenarios.single_joint import SingleJointScenario, MakeSingleJointDiagram
        >>> from pydrake.systems.analysis import Simulator
        >>> diagram, _ = MakeSingleJointDiagram(SingleJointScenario(kd=500.0))
        >>> sim = Simulator(diagram)
        >>> ctx = sim.get_mutable_context()
        >>> diagram.GetInputPort("desired_state").FixValue(ctx, [0.01, 0.0])
        ...  # doctest: +ELLIPSIS
        <...>
        >>> diagram.GetInputPort("disturbance_torque").FixValue(ctx, [0.0])  # doctest: +ELLIPSIS
        <...>
        >>> monitor = MonitorDivergence(sim, diagram, limit=1e3)
        >>> _ = sim.AdvanceTo(0.5)
        >>> monitor.diverged
        True
    """

    def __init__(
        self,
        simulator,
        diagram,
        limit: float,
        check_every: int = 1,
        watch: dict | None = None,
        check_period: float | None = None,
    ):
        if check_period is not None and not check_period > 0:
            raise ValueError(f"check_period: {check_period!r} is not > 0")
        self.check_period = None if check_period is None else float(check_period)
        self._diagram = diagram
        self._watch = dict(watch or {})
        self._limit = float(limit)
        self._every = max(int(check_every), 1)
        self._count = 0
        self.diverged = False
        self.time = None
        self.signal = None
        self.value = None
        if self.check_period is None:
            simulator.set_monitor(self._monitor)

    def _monitor(self, context):

        self._count += 1
        if self._count % self._every or not self.check(context):
            return EventStatus.DidNothing()
        return EventStatus.ReachedTermination(self._diagram, f"diverged: {self.signal}")

    def _nan_allowed(self, context) -> np.ndarray:
        """Per discrete state (in group order): whether it belongs to a system that reads a fault as NaN
        (``reads_faults_as_nan``: the bridges, the reconstruction's stuck detector): a lost channel is a sensor
        fault, which the loop handles and reports, not a divergence."""
        if getattr(self, "_allowed", None) is None:
            prefixes = [
                leaf.GetSystemPathname().lstrip(":").replace("::", "/") + "/"
                for leaf in _leaf_systems(self._diagram)
                if getattr(leaf, "reads_faults_as_nan", False)
            ]
            names = StateNames(self._diagram, context, continuous=False) if prefixes else []
            self._allowed = np.array([any(n.startswith(p) for p in prefixes) for n in names], bool)
        return self._allowed

    def check(self, context) -> bool:
        """Looks at the state and the watched signals now; True (and the details recorded) if diverged."""
        parts = [("continuous", context.get_continuous_state_vector().CopyToVector())]
        for g in range(context.num_discrete_state_groups()):
            parts.append((f"discrete{g}", context.get_discrete_state(g).CopyToVector()))
        offset = 0
        for kind, x in parts:
            bad = ~np.isfinite(x) | (np.abs(x) > self._limit)
            if kind != "continuous":
                allowed = self._nan_allowed(context)[offset : offset + x.size] if np.any(np.isnan(x)) else None
                offset += x.size
                if allowed is not None and allowed.size == x.size:
                    bad &= ~(np.isnan(x) & allowed)
            if np.any(bad):
                i = int(np.argmax(bad))
                self.diverged, self.time, self.value = True, context.get_time(), float(x[i])
                self.signal = self._name(context, kind, i)
                return True
        for name, (port, sel, limit) in self._watch.items():
            owner = port.get_system()
            y = np.asarray(port.Eval(context if owner is self._diagram else owner.GetMyContextFromRoot(context)))[sel]
            bad = ~np.isfinite(y) | (np.abs(y) > limit)
            if np.any(bad):
                i = int(np.argmax(bad))
                self.diverged, self.time, self.value = True, context.get_time(), float(y[i])
                self.signal = f"{name} {port.get_name()}[{(sel.start or 0) + i}]"
                self._limit = float(limit)
                return True
        return False

    def _name(self, context, kind: str, i: int) -> str:

        if kind == "continuous":
            names = StateNames(self._diagram, context, continuous=True)
        else:
            g = int(kind[len("discrete") :])
            offset = sum(context.get_discrete_state(k).size() for k in range(g))
            names = StateNames(self._diagram, context, continuous=False)
            i += offset
        return names[i] if i < len(names) else f"{kind} state [{i}]"

    def raise_if_diverged(self) -> None:
        """Raises DivergenceError (signal, value, time) if the monitor stopped the run."""
        if self.diverged:
            raise DivergenceError(
                f"simulation diverged: {self.signal} = {self.value:.4g} "
                f"(limit {self._limit:g}) at t = {self.time:.4f} s"
            )


def MonitorDivergence(
    simulator,
    diagram,
    limit: float,
    *,
    check_every: int = 1,
    watch: dict | None = None,
    check_period: float | None = None,
) -> DivergenceMonitor:
    """Installs a DivergenceMonitor on ``simulator`` and returns it (see the class)."""
    return DivergenceMonitor(simulator, diagram, limit, check_every, watch, check_period)


def AdvanceChecked(simulator, monitor: DivergenceMonitor, t_final: float) -> None:
    """``simulator.AdvanceTo(t_final)``, raising DivergenceError if the monitor stopped it (with a
    ``check_period``: in chunks of it, checked between them; a discrete loop steps the same either way)."""
    if monitor.check_period is None:
        simulator.AdvanceTo(t_final)
    else:
        t = simulator.get_context().get_time()
        while t < t_final and not monitor.diverged:
            t = min(t + monitor.check_period, t_final)
            simulator.AdvanceTo(t)
            monitor.check(simulator.get_context())
    monitor.raise_if_diverged()
