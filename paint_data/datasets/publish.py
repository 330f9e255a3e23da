"""Dataset card and upload to the Hugging Face Hub (through huggingface_hub, as lerobot does)."""

from __future__ import annotations

import json
import re
from pathlib import Path

from paint_data.datasets.inspect import inspect_dataset
from paint_data.datasets.loader import CACHE_DIR
from paint_data.datasets.schema import descriptions
from paint_data.datasets.writer import DatasetError

__all__ = ["dataset_card", "publish"]

REPO_ID = re.compile(r"^[A-Za-z0-9][\w.-]*/[A-Za-z0-9][\w.-]*$")


def dataset_card(root: Path, repo_id: str) -> str:
    """The README.md the Hub shows: features with units and frames, provenance, layout."""
    info = json.loads((root / "meta" / "info.json").read_text())
    run = json.loads((root / "meta" / "paint_data.json").read_text())
    text = descriptions(teacher="teacher.action_mean" in info["features"],
                        estimator="observation.estimated.wrench" in info["features"],
                        embodiment=run.get("env", {}).get("embodiment", "arm"))
    rows = "\n".join(f"| `{name}` | {tuple(spec['shape'])} | {text.get(name, 'lerobot index')} |"
                     for name, spec in info["features"].items())
    env = run.get("env", {})
    return f"""---
license: mit
task_categories:
- robotics
tags:
- LeRobot
- paint-data
- cooperative-transport
configs:
- config_name: default
  data_files: data/*/*.parquet
---

# {repo_id}

Simulated cooperative transport (PAINT): a Spot with a 6-DoF arm holds one end of a payload
while a partner guides it through the wrench it applies at the other end. LeRobot v3.0 format,
{info['fps']} fps, {info['total_episodes']} episodes, {info['total_frames']} frames.

## Provenance
- simulator: {run.get('simulator')}; robot: Boston Dynamics Spot with arm (judo-rai 0.1.0
  `spot_primitive` model, MIT) on the judo-rai pretrained locomotion policy
- acting policy: `{run.get('policy')}`; run seed {run.get('seed')}; paint-data commit
  `{run.get('commit')}`
- terrain `{env.get('terrain', {}).get('kind')}`, payload `{env.get('payload', {}).get('preset')}`,
  profile `{env.get('profile', {}).get('name')}`, mass range {env.get('mass_range_kg')} kg,
  episode {env.get('episode_seconds')} s

## Features
| feature | shape | meaning (units, frame) |
|---|---|---|
{rows}

Per-episode metadata (`paint/seed`, `paint/payload_mass_kg`, `paint/payload_preset`,
`paint/terrain`, `paint/profile`, `paint/policy`, `paint/termination`, `paint/return`) is in
`meta/episodes/`. One MCAP log per episode (Foxglove) is under `mcap/` when recorded.

```python
from lerobot.datasets import LeRobotDataset
dataset = LeRobotDataset("{repo_id}")
```
"""


def _files(root: Path) -> list[Path]:
    return sorted(p for p in root.rglob("*") if p.is_file()
                  and CACHE_DIR not in p.parts and not p.name.startswith("."))


def publish(root: str | Path, repo_id: str, private: bool = False,
            dry_run: bool = False) -> dict:
    """Validate ``root``, write its card, and upload it (``dry_run``: only list the files)."""
    root = Path(root)
    if not REPO_ID.match(repo_id):
        raise DatasetError(f"--repo-id must look like ORG/NAME, got {repo_id!r}")
    report = inspect_dataset(root)
    if report["problems"]:
        raise DatasetError(f"{root} is not valid: {report['problems'][0]} "
                           f"({len(report['problems'])} problems; see `paint-data inspect`)")
    card = dataset_card(root, repo_id)
    (root / "README.md").write_text(card)
    files = [str(p.relative_to(root)) for p in _files(root)]
    result = {"repo_id": repo_id, "private": private, "files": files,
              "bytes": sum((root / f).stat().st_size for f in files), "uploaded": False}
    if dry_run:
        return result
    from huggingface_hub import HfApi
    from huggingface_hub.errors import HfHubHTTPError

    api = HfApi()
    try:
        api.create_repo(repo_id, repo_type="dataset", private=private, exist_ok=True)
        api.upload_folder(folder_path=str(root), repo_id=repo_id, repo_type="dataset",
                          ignore_patterns=[f"{CACHE_DIR}/*", ".*"])
        api.create_tag(repo_id, tag="v3.0", repo_type="dataset", exist_ok=True)
    except (HfHubHTTPError, OSError, ValueError) as error:
        raise DatasetError(f"upload to {repo_id} failed: {str(error).splitlines()[0]}; "
                           "check `huggingface-cli login` and the network") from None
    result["uploaded"] = True
    return result
