"""The nine-subtask tool change (Gattringer et al. §7): grasp, lift, displace, insert, release, and the cache."""

import numpy as np
import pytest

import basesense.diagrams.scenarios.tool_change as tool_change
from basesense.diagrams.scenarios.tool_change import SUBTASKS, RunToolChange, Schedule, ToolChangeScenario
from basesense.plants.validation import ConfigError


def _short(**kw):
    s = ToolChangeScenario(
        approach_height=2e-3,
        engage_time=0.05,
        unlock_time=0.02,
        lock_time=0.02,
        release_time=0.02,
        displace_time=0.15,
        dwell=0.03,
        **kw,
    )
    s.insertion.sensor, s.insertion.speed, s.insertion.hold, s.insertion.gap = "load_cells", 0.03, 0.05, 5e-4
    # A shallower clamp keeps the test short; noise-free bridges make the restored run repeat the fresh one
    # (the noise generator's state is not in the Context: a restore draws a new realization from the seed).
    s.insertion.toolholder.bore_depth, s.insertion.toolholder.band_length = 0.006, 0.002
    s.insertion.sensor.bridges.channel.noise_density = 0.0
    return s


def test_schedule_is_the_papers_sequence_with_the_displacement_in_subtask_5():
    s = _short(dx=6e-4, dy=-2e-4, dtheta=0.004)
    subtasks, path = Schedule(s)
    assert [x.name for x in subtasks] == list(SUBTASKS)
    assert all(a.t_end == pytest.approx(b.t_start) for a, b in zip(subtasks, subtasks[1:], strict=False))
    by = {x.name: x for x in subtasks}
    h = s.insertion.toolholder
    # Lifted: the tool's bottom `gap` above the holder; inserted: the seat (+ standoff); returned: the start.
    assert by["4_lift"].p_end[2] - by["6_insert"].p_end[2] == pytest.approx(
        h.bore_depth + s.insertion.gap - s.insertion.standoff
    )
    # The displacement, in W (the TCP's z points down: its y is W's -y), appears in 5 and is undone in 9.
    np.testing.assert_allclose(by["5_displace"].p_end[:2] - by["4_lift"].p_end[:2], [6e-4, 2e-4], atol=1e-12)
    np.testing.assert_allclose(by["5_displace"].theta_end, [0.004, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(by["9_return"].p_end, by["1_approach"].p_end + [0, 0, s.approach_height], atol=1e-12)
    # The reference is at rest at every subtask boundary (trapezoidal legs).
    v = path.derivative(1)
    assert max(np.abs(v.value(x.t_end)).max() for x in subtasks) < 1e-12


@pytest.mark.slow
def test_cycle_grasps_lifts_inserts_releases_and_the_cached_state_reproduces_it(tmp_path, monkeypatch):
    monkeypatch.setattr(tool_change, "CacheDir", lambda: tmp_path)
    s = _short(dx=6e-4, stop_after=6)
    first = RunToolChange(s).metrics
    assert not first["restored_subtasks_1_to_4"] and len(list(tmp_path.glob("*.npz"))) == 1
    sub = first["subtasks"]
    h = s.insertion.toolholder
    # Grasped and carried: after the lift the tool's bottom is out of the bore, `gap` above the holder.
    assert sub["4_lift"]["tool_bottom_above_seat_m"] == pytest.approx(h.bore_depth + s.insertion.gap, abs=5e-4)
    assert sub["2_engage"]["tool_bottom_above_seat_m"] < 5e-4  # still in its seat when grasped
    # Displaced 0.6 mm (6x the clearance), the load-cell admittance inserts it within the paper's limits.
    assert first["seated"] and first["success"] and sub["6_insert"]["max_lateral_force_N"] > 5.0
    # The full cycle from the cache: the same insertion, then the release.
    s.stop_after = 9
    full = RunToolChange(s).metrics
    assert full["restored_subtasks_1_to_4"]
    assert full["subtasks"]["6_insert"]["max_force_N"] == pytest.approx(sub["6_insert"]["max_force_N"], rel=1e-6)
    end = full["subtasks"]["9_return"]
    assert end["tool_bottom_above_seat_m"] < s.insertion.seat_tolerance  # left in the holder
    assert end["max_force_N"] < 1.0  # released: nothing reaches the EE any more


def test_bad_input():
    s = ToolChangeScenario()
    s.insertion.dx = 1e-3
    with pytest.raises(ConfigError, match="insertion.dx"):
        s.validate()
    with pytest.raises(ConfigError, match="stop_after"):
        ToolChangeScenario(stop_after=10).validate()
