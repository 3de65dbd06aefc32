"""Files the library reads back (a sweep's header and results, the tool change's state cache) are refused with a
message naming the file when corrupt or truncated, never half-loaded."""

import pytest

from basesense.diagrams.analysis.sweep import HEADER_FILE, RESULTS_FILE, LoadSweep, RunSweep, SweepSpec
from basesense.diagrams.scenarios import tool_change
from basesense.plants.validation import ConfigError


@pytest.fixture
def sweep(tmp_path):
    spec = SweepSpec(scenario="tests.sweep_crash_scenario:SPEC", grid={"value": [1.0, 2.0, 3.0]}, base="{}")
    RunSweep(spec, tmp_path / "s", workers=1, progress=False)
    return tmp_path / "s"


def test_a_results_line_that_is_no_row_is_refused_by_line(sweep):
    path = sweep / RESULTS_FILE
    lines = path.read_text().splitlines()
    lines[2] = lines[2].split(",", 1)[0] + ",garbage"  # the second row: its point id, then garbage
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ConfigError, match=rf"{RESULTS_FILE}: line 3 is not a row of this sweep"):
        LoadSweep(sweep)


def test_a_line_cut_by_a_kill_is_dropped_not_read(sweep):
    path = sweep / RESULTS_FILE
    text = path.read_text()
    path.write_text(text[: len(text) - 5])  # the last line loses its end (and its newline)
    assert len(LoadSweep(sweep).rows) == 2


@pytest.mark.parametrize("text, what", [('{"keys": ["value"], "metr', "corrupt JSON"), ("[1, 2]", "no keys")])
def test_a_corrupt_sweep_header_is_refused(sweep, text, what):
    (sweep / HEADER_FILE).write_text(text)
    with pytest.raises(ConfigError, match=f"{HEADER_FILE}: not a sweep header .*{what}"):
        LoadSweep(sweep)


def test_a_corrupt_tool_change_cache_is_refused_before_anything_is_set(tmp_path, monkeypatch):
    monkeypatch.setattr(tool_change, "CacheDir", lambda: tmp_path)
    s = tool_change.ToolChangeScenario(stop_after=5)
    (tmp_path / f"{tool_change._cache_key(s)}.npz").write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(ConfigError, match="corrupt or foreign tool-change cache"):
        tool_change.RunToolChange(s)
