"""Publishing (paint_data/datasets/publish.py): the dataset card and the file list, dry run."""

import shutil

import pytest

from paint_data.datasets.loader import CACHE_DIR, HistoryWindows
from paint_data.datasets.publish import publish
from paint_data.errors import PaintDataError


def test_publish_dry_run_writes_a_card_and_lists_files(dataset, tmp_path):
    root = tmp_path / "ds"
    shutil.copytree(dataset, root)  # publish writes README.md: not into the shared fixture
    HistoryWindows(root, 2, ["observation.state"])  # builds the cache publish must leave out
    assert (root / CACHE_DIR).is_dir()
    result = publish(root, "paint-lab/transport-test", dry_run=True)
    assert not result["uploaded"] and "meta/info.json" in result["files"]
    assert not any(CACHE_DIR in f for f in result["files"])
    card = (root / "README.md").read_text()
    assert "observation.privileged.wrench" in card and "N·m" in card and "MuJoCo" in card
    assert "paint-lab/transport-test" in card
    with pytest.raises(PaintDataError, match="ORG/NAME"):
        publish(root, "no-slash", dry_run=True)
