"""History windows (paint_data/datasets/loader.py) on a real collection, against lerobot."""

import numpy as np
import pytest

from paint_data.datasets.loader import HistoryWindows
from paint_data.errors import PaintDataError

# The `dataset` fixture (3 episodes of 1 s, batches of 2) is in conftest.py.


def test_history_windows_match_lerobot_delta_timestamps(dataset):
    from lerobot.datasets import LeRobotDataset

    keys = ["observation.state", "observation.privileged.wrench"]
    history = 8
    deltas = [(i - history + 1) / 50 for i in range(history)]
    ds = LeRobotDataset("paint/test", root=dataset, delta_timestamps={k: deltas for k in keys})
    windows = HistoryWindows(dataset, history, keys)
    picks = np.array([0, 3, 7, 8, 52, 100, 149])
    batch = windows.batch(picks)
    for row, index in enumerate(picks):
        item = ds[int(index)]
        for key in keys:
            np.testing.assert_array_equal(batch[key][row], item[key].numpy())
            np.testing.assert_array_equal(batch[f"{key}_is_pad"][row],
                                          item[f"{key}_is_pad"].numpy())
    assert windows.window("observation.state").shape == (150, 8, 18)
    item = windows.torch_dataset()[52]
    assert tuple(item["observation.state"].shape) == (8, 18)
    with pytest.raises(PaintDataError, match="longer than episode"):
        HistoryWindows(dataset, 51, keys)
    with pytest.raises(PaintDataError, match="no feature 'observation.nope'"):
        HistoryWindows(dataset, 4, ["observation.nope"])
