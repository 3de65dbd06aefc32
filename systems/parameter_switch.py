"""A two-way switch between vector signals, thrown between simulation segments.

The tool change (``diagrams/scenarios/tool_change.py``) grasps and releases a tool: while it is held,
the EE wrench includes the tool's contact and the controller's model includes the tool's
mass; while it is not, neither does. The switch's position is a Context parameter, so a
cached context carries it, and ``Set`` throws it between two ``AdvanceTo`` calls (the
diagram's structure does not change).

Input ports:
    off: The signal while the switch is off (n).
    on: The signal while it is on (n).

Output ports:
    y: ``on`` if the switch is on, else ``off`` (n), direct feedthrough, same units.

Examples:
    >>> from basesense.systems.parameter_switch import ParameterSwitch
    >>> switch = ParameterSwitch(2)
    >>> ctx = switch.CreateDefaultContext()
    >>> _ = switch.GetInputPort("off").FixValue(ctx, [0.0, 0.0])
    >>> _ = switch.GetInputPort("on").FixValue(ctx, [1.0, 2.0])
    >>> switch.Set(ctx, True)
    >>> switch.get_output_port().Eval(ctx).tolist()
    [1.0, 2.0]
"""

from pydrake.systems.framework import BasicVector, LeafSystem


class ParameterSwitch(LeafSystem):
    """Passes ``on`` or ``off`` through by a Context parameter; see the module docstring.

    Args:
        n: Signal size.
        on: Initial position.
    """

    def __init__(self, n: int, on: bool = False):
        super().__init__()
        self._index = self.DeclareNumericParameter(BasicVector([1.0 if on else 0.0]))
        self._off = self.DeclareVectorInputPort("off", n)
        self._on = self.DeclareVectorInputPort("on", n)
        self.DeclareVectorOutputPort("y", n, self._calc)

    def Set(self, context, on: bool) -> None:
        """Throws the switch in ``context``."""
        context.get_mutable_numeric_parameter(self._index).SetAtIndex(0, 1.0 if on else 0.0)

    def IsOn(self, context) -> bool:
        """The switch's position in ``context``."""
        return context.get_numeric_parameter(self._index).GetAtIndex(0) > 0.5

    def _calc(self, context, output) -> None:
        port = self._on if self.IsOn(context) else self._off
        output.SetFromVector(port.Eval(context))
