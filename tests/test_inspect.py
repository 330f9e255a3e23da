"""Dataset inspection (paint_data/datasets/inspect.py): damaged files are named."""

from small_data import collect_small as _collect

from paint_data.datasets.inspect import inspect_dataset


def test_inspect_names_truncated_and_missing_files(tmp_path):
    out = tmp_path / "broken"
    _collect(out, episodes=2, batch_size=1)
    assert inspect_dataset(out)["problems"] == []
    data_file = out / "data" / "chunk-000" / "file-001.parquet"
    data_file.write_bytes(data_file.read_bytes()[:500])
    mcap_file = out / "mcap" / "episode_000000.mcap"
    mcap_file.write_bytes(mcap_file.read_bytes()[:3000])
    problems = inspect_dataset(out)["problems"]
    assert any("data/chunk-000/file-001.parquet is corrupt or truncated" in p for p in problems)
    assert any("mcap/episode_000000.mcap" in p for p in problems)
    (out / "meta" / "info.json").unlink()
    problems = inspect_dataset(out)["problems"]
    assert problems == [f"missing {out / 'meta' / 'info.json'}"]
