"""Small real collections shared by several test files (imported like ``cli_run``)."""

import numpy as np
import pyarrow.parquet as pq

from paint_data.collect.run import CollectConfig, collect
from paint_data.sim.env import EnvConfig

SHORT = EnvConfig(episode_seconds=1.0)


def collect_small(path, **kw):
    """``collect`` into ``path`` with 1 s episodes; 3 episodes in batches of 2 unless told."""
    kw.setdefault("episodes", 3)
    kw.setdefault("batch_size", 2)
    kw.setdefault("env", SHORT)
    return collect(CollectConfig(out=str(path), **kw))


def read_data(path):
    """Every column of a dataset's parquet files, concatenated in file order."""
    tables = [pq.read_table(p) for p in sorted((path / "data").glob("*/*.parquet"))]
    return {name: np.concatenate([np.asarray(t.column(name).to_pylist()) for t in tables])
            for name in tables[0].column_names}


def episode_meta(path):
    """The rows of ``meta/episodes``, in episode order."""
    return [row for p in sorted((path / "meta" / "episodes").glob("*/*.parquet"))
            for row in pq.read_table(p).to_pylist()]
