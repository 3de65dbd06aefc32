"""Watching a run and keeping it: a Meshcat server for a command, each arm it simulates drawn, the run recorded
and written as a self-contained HTML animation (Meshcat's static HTML: it opens offline in any browser).

``MeshcatRecording`` is a context manager around a command: while it is open every station ``MakeStation`` builds
gets a ``MeshcatVisualizer`` (``basesense.plants.station.StationHook``), so no scenario takes a visualizer of its
own. The animation holds one simulated run: when a simulation of another station starts publishing, the
recording starts over, so a command that simulates several (``track --controller all``: one a controller)
leaves the last one. The visualizer publishes at the whole multiple of the station's step nearest 1/32 s: a
publish between two steps would add a step boundary the unrecorded run does not have.

Examples:
    >>> from pathlib import Path
    >>> import tempfile
    >>> from basesense.diagrams.analysis.recording import MeshcatRecording
    >>> from basesense.diagrams.scenarios.static import RunStatic, StaticScenario
    >>> scenario = StaticScenario()
    >>> scenario.settle_time = 0.2
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     with MeshcatRecording(record_to=Path(folder) / "static.html") as recording:
    ...         _ = RunStatic(scenario, with_modes=False)
    ...     (Path(folder) / "static.html").stat().st_size > 1e6, recording.runs  # doctest: +ELLIPSIS
    meshcat: the recording is .../static.html (opens offline in a browser)
    (True, 1)
"""

import sys
from pathlib import Path

from pydrake.autodiffutils import AutoDiffXd
from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, StartMeshcat
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from basesense.plants.station import StationHook
from basesense.plants.validation import ConfigError

#: About how often the visualizer publishes [s] (Meshcat's default rate); rounded to the station's step.
VISUAL_PERIOD = 1.0 / 32.0
#: Where the camera stands and what it looks at [m, in W]: the arm and a toolholder in front of it.
CAMERA = ([1.5, -1.0, 0.8], [0.6, 0.0, 0.3])


def CheckRecordPath(value: str | Path, option: str = "--meshcat-record") -> Path:
    """The path a recording is written to: a ``.html`` file in a folder that exists.

    Raises:
        ConfigError: naming ``option``, for another suffix, a missing folder, or a path that is a folder.
    """
    path = Path(value)
    if path.suffix.lower() != ".html":
        raise ConfigError(f"{option}: '{value}' is not an .html file (the recording is Meshcat's static HTML)")
    if path.is_dir():
        raise ConfigError(f"{option}: '{value}' is a folder; give the file to write")
    if not path.parent.is_dir():
        raise ConfigError(f"{option}: the folder of '{value}' does not exist")
    return path


@TemplateSystem.define("_RunGate_", T_list=[float, AutoDiffXd])
def _RunGate_(T):
    class Impl(LeafSystem_[T]):
        """Publishes with its station's visualizer; the first publish of a run tells the recording which station
        is simulating (AutoDiff copies, as linearizations make, never publish)."""

        def _construct(self, recording=None, period=VISUAL_PERIOD, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._recording, self._period = recording, float(period)
            self.DeclarePeriodicPublishEvent(self._period, 0.0, self._publish)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._recording, other._period, converter)

        def _publish(self, context):
            if self._recording is not None:
                self._recording._running(self)

    return Impl


_RunGate = _RunGate_[None]


class MeshcatRecording:
    """A Meshcat for the ``with`` block: every station built in it drawn, the last simulated run recorded.

    Args:
        record_to: Where the animation is written on a clean exit (``CheckRecordPath``); None: nothing written.
        live: Print the server's URL at the start, for watching in a browser while the run goes.
        camera: (eye, target) [m, in W].

    Attributes:
        meshcat: The Meshcat server (open from ``__enter__`` until the object is dropped).
        stations: Stations drawn so far.
        runs: Simulations of a station that published so far (the recording holds the last).
    """

    def __init__(self, record_to: str | Path | None = None, live: bool = False, camera: tuple = CAMERA):
        self.record_to = None if record_to is None else CheckRecordPath(record_to)
        self.live, self.camera = bool(live), camera
        self.meshcat, self.stations, self.runs = None, 0, 0
        self._current, self._hook = None, None

    def __enter__(self) -> "MeshcatRecording":
        self.meshcat = StartMeshcat()
        self.meshcat.SetCameraPose(*self.camera)
        if self.live:
            print(f"meshcat: {self.meshcat.web_url()} (the run is recorded; replay it there)")
        self._hook = StationHook(self._draw)
        self._hook.__enter__()
        return self

    def _draw(self, builder, scene_graph, config) -> None:
        step = float(config.time_step)
        params = MeshcatVisualizerParams()
        params.publish_period = step * max(1, round(VISUAL_PERIOD / step)) if step > 0 else VISUAL_PERIOD
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, self.meshcat, params)
        builder.AddSystem(_RunGate(self, params.publish_period))
        self.stations += 1

    def _running(self, gate) -> None:
        if gate is not self._current:  # another station's run: the recording starts over
            self._current = gate
            self.runs += 1
            self.meshcat.DeleteRecording()
            self.meshcat.StartRecording()

    def __exit__(self, kind, value, traceback) -> bool:
        self._hook.__exit__(kind, value, traceback)
        if self._current is not None:
            self.meshcat.StopRecording()
            self.meshcat.PublishRecording()
        if kind is None and self.record_to is not None:
            if self.runs == 0:
                raise ConfigError("--meshcat-record: the command simulated no arm (nothing to record)")
            self.record_to.write_text(self.meshcat.StaticHtml())
            print(f"meshcat: the recording is {self.record_to} (opens offline in a browser)")
        return False


def WaitForEnter(prompt: str = "press Enter to close Meshcat ") -> None:
    """Keeps a live Meshcat up until Enter, in an interactive terminal only: with no terminal (a pipe, a closed
    or absent standard input, end of input) it returns at once."""
    stdin = sys.stdin
    try:
        interactive = stdin is not None and not stdin.closed and stdin.isatty()
    except (ValueError, OSError):  # a descriptor closed under Python's feet
        interactive = False
    if not interactive:
        return
    try:
        input(prompt)
    except EOFError:  # end of input (Ctrl-D) closes it as Enter does
        print()
