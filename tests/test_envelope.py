"""The LL command envelope (paint_data/sim/envelope.py): a tiny measured grid, and the
summary on hand-made rows."""


from paint_data.sim.env import EnvConfig
from paint_data.sim.envelope import envelope_summary, measure_envelope

ROW_KEYS = {"mass_kg", "vx", "vy", "wz", "fell", "reason", "speed_ratio", "yaw_ratio"}


def test_standing_and_slow_commands_hold_and_track():
    grid = {"vx": (0.0, 0.5), "vy": (0.0,), "wz": (0.0, 0.5)}
    rows = measure_envelope(masses_kg=(0.0,), grid=grid, seconds=2.5)
    assert len(rows) == 4 and all(set(r) == ROW_KEYS for r in rows)
    by_command = {(r["vx"], r["vy"], r["wz"]): r for r in rows}
    assert set(by_command) == {(0.0, 0.0, 0.0), (0.5, 0.0, 0.0), (0.0, 0.0, 0.5),
                               (0.5, 0.0, 0.5)}
    assert all(r["mass_kg"] == 0.0 for r in rows)
    assert all(not r["fell"] and r["reason"] == "none" for r in rows), rows
    stand = by_command[(0.0, 0.0, 0.0)]
    assert stand["speed_ratio"] is None and stand["yaw_ratio"] is None  # nothing commanded
    walk = by_command[(0.5, 0.0, 0.0)]
    # README: tracking inside the envelope is >= 0.67 of the command (this one: about 0.96)
    assert 0.67 <= walk["speed_ratio"] <= 1.2 and walk["yaw_ratio"] is None, walk
    turn = by_command[(0.0, 0.0, 0.5)]
    assert turn["speed_ratio"] is None and 0.6 <= turn["yaw_ratio"] <= 1.3, turn
    both = by_command[(0.5, 0.0, 0.5)]
    assert 0.67 <= both["speed_ratio"] <= 1.2 and 0.6 <= both["yaw_ratio"] <= 1.3, both
    summary = envelope_summary(rows, [0.0])["0.0"]
    assert summary["commands"] == summary["commands_inside"] == 4
    assert summary["falls"] == summary["falls_inside"] == 0
    assert summary["min_speed_ratio_inside"] == min(walk["speed_ratio"], both["speed_ratio"])


def _row(mass, vx, vy, wz, fell, speed=None, yaw=None):
    return {"mass_kg": mass, "vx": vx, "vy": vy, "wz": wz, "fell": fell,
            "reason": "fall" if fell else "none", "speed_ratio": speed, "yaw_ratio": yaw}


def test_summary_counts_falls_overall_and_inside_the_default_envelope():
    # default clip region: |vx|, |vy|, |wz| <= 1 and vx^2 + vy^2 + wz^2 <= 2
    assert tuple(EnvConfig().envelope) == (1.0, 1.0, 1.0, 1.0, 2.0)
    rows = [
        _row(0.0, 0.5, 0.0, 0.0, False, speed=0.9),  # inside
        _row(0.0, 1.0, 1.0, 0.0, False, speed=0.8),  # inside, on the combined bound (2)
        _row(0.0, 0.0, 0.0, 1.0, False, yaw=0.7),  # inside, on the wz bound
        _row(0.0, 1.0, 0.0, 1.0, True, speed=0.85, yaw=0.75),  # inside (2), fell
        _row(0.0, 1.5, 0.0, 0.0, True, speed=0.3),  # outside: vx > 1
        _row(0.0, 1.0, 1.0, 1.0, True, speed=0.2, yaw=0.1),  # outside: combined 3 > 2
        _row(0.0, 0.0, 0.0, 0.0, False),  # inside, standing
        _row(0.0, -0.5, 0.5, -0.5, False, speed=0.95, yaw=0.45),  # inside (0.75)
        _row(5.0, 0.5, 0.0, 0.0, False, speed=0.7),  # inside
        _row(5.0, 0.0, 0.0, 0.5, False, yaw=0.6),  # inside
        _row(5.0, 0.0, 0.0, 1.5, True, yaw=0.05),  # outside: wz > 1
    ]
    summary = envelope_summary(rows, [0.0, 5.0])
    assert set(summary) == {"0.0", "5.0"}
    light, heavy = summary["0.0"], summary["5.0"]
    assert light["commands"] == 8 and light["falls"] == 3
    assert light["commands_inside"] == 6 and light["falls_inside"] == 1
    assert light["min_speed_ratio_inside"] == 0.8  # not 0.3 / 0.2: those are outside
    assert light["min_yaw_ratio_inside"] == 0.45  # not 0.1
    assert light["falling_commands"] == [[1.0, 0.0, 1.0], [1.5, 0.0, 0.0], [1.0, 1.0, 1.0]]
    assert heavy["commands"] == 3 and heavy["falls"] == 1
    assert heavy["commands_inside"] == 2 and heavy["falls_inside"] == 0
    assert heavy["min_speed_ratio_inside"] == 0.7 and heavy["min_yaw_ratio_inside"] == 0.6
    assert heavy["falling_commands"] == [[0.0, 0.0, 1.5]]


def test_summary_counts_a_zero_tracking_ratio_as_the_worst():
    rows = [_row(0.0, 0.5, 0.0, 0.0, False, speed=0.9),
            _row(0.0, 0.25, 0.0, 0.0, False, speed=0.0),
            _row(0.0, 0.0, 0.0, 0.5, False, yaw=0.8)]
    assert envelope_summary(rows, [0.0])["0.0"]["min_speed_ratio_inside"] == 0.0
