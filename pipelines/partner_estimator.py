"""The intent estimator trained with every partner, DAgger-style (issue 30).

    python pipelines/partner_estimator.py --out runs/partner_estimator      # ~45 min, 2 cores

The shipped estimator (``artifacts/estimator/``) was trained jointly with the student on the
scripted partner alone; with the emergent leaders its online error is 2-2.6x its scripted
error. This recipe trains an estimator of the same form (MLP, H = 8, o_trans -> Fx, Fy, tau_z)
on the scripted partner and the three leaders (impedance x a stiffness scale drawn from
``LEADER_STIFFNESS_SCALE``), with the shipped teacher acting:

    round 0   the teacher on the true wrench (512 scripted + 256 per leader episodes)
    round k   the teacher acting on round k-1's estimate (``collect --estimator``,
              ``--estimator-mode drive``) through the deployment low-pass, the true wrench
              recorded as the target; then the estimator retrained on the datasets
              :data:`ROUNDS` lists

Each round's datasets go to ``--data`` and its estimator to ``--out/round_K``; a step whose
output exists is reused, so a killed run resumes. ``--out/estimator.onnx`` is the last round's.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from functools import partial
from pathlib import Path

import yaml

from paint_data.validation import check_count, check_input_file, check_options

ROOT = Path(__file__).resolve().parents[1]
KINDS = ("scripted", "impedance-leader", "human-walker", "robot-leader")
SHORT = {"scripted": "rhr", "impedance-leader": "imp", "human-walker": "hum",
         "robot-leader": "rob"}
LEADER_STIFFNESS_SCALE = (0.5, 4.0)  # x the leader's impedance, per episode
# per round: episodes per partner kind, the low-pass (s) the acting teacher sees the estimate
# through (None: round 0 acts on the true wrench), the datasets the round's estimator trains
# on (round, kind), and its training config
ROUNDS = (
    {"episodes": (512, 256, 256, 256), "lowpass_s": None,
     "train": [(0, kind) for kind in KINDS], "config": {}},
    {"episodes": (256, 128, 128, 128), "lowpass_s": 0.25,
     "train": [(r, kind) for r in (0, 1) for kind in KINDS], "config": {}},
    {"episodes": (256, 256, 384, 256), "lowpass_s": 0.1,
     "train": [(0, "scripted")] + [(r, kind) for r in (1, 2) for kind in KINDS],
     "config": {"batch_size": 1024}},
)


def dataset(data: Path, round_index: int, kind: str) -> Path:
    return data / f"{SHORT[kind]}_r{round_index}"


def collect_command(args, round_index: int, kind: str, configs: Path) -> list[str]:
    """The ``paint-data collect`` of one round's partner kind."""
    spec = ROUNDS[round_index]
    env: dict = {}
    if spec["lowpass_s"]:
        env["wrench_lowpass_s"] = spec["lowpass_s"]
    if kind != "scripted":
        env["leader"] = {"stiffness_scale_range": list(LEADER_STIFFNESS_SCALE)}
    episodes = max(1, round(spec["episodes"][KINDS.index(kind)] * args.budget_scale))
    command = [sys.executable, "-m", "paint_data.cli", "collect", "--policy",
               f"teacher:{args.teacher}", "--episodes", str(episodes),
               "--episode-seconds", f"{args.episode_seconds:g}",
               "--seed", str(100 * round_index + (1 if kind == "scripted" else
                                                  10 + KINDS.index(kind))),
               "--workers", str(args.workers), "--batch-size", "64", "--formats", "lerobot",
               "--out", str(dataset(args.data, round_index, kind))]
    if kind != "scripted":
        command += ["--partner", kind]
    if env:
        path = configs / f"collect_r{round_index}_{SHORT[kind]}.yaml"
        path.write_text(yaml.safe_dump({"env": env}))
        command += ["--config", str(path)]
    if round_index:
        command += ["--estimator", str(estimator(args.out, round_index - 1)),
                    "--estimator-mode", "drive"]
    return command


def estimator(out: Path, round_index: int) -> Path:
    return out / f"round_{round_index}" / "estimator.onnx"


def train_command(args, round_index: int, configs: Path) -> list[str]:
    """The ``paint-data train-estimator`` of one round."""
    spec = ROUNDS[round_index]
    command = [sys.executable, "-m", "paint_data.cli", "train-estimator", "--history", "8",
               "--out", str(args.out / f"round_{round_index}")]
    for r, kind in spec["train"]:
        command += ["--dataset", str(dataset(args.data, r, kind))]
    if args.epochs is not None:
        command += ["--epochs", str(args.epochs)]
    if spec["config"]:
        path = configs / f"train_r{round_index}.yaml"
        path.write_text(yaml.safe_dump(spec["config"]))
        command += ["--config", str(path)]
    return command


def _run(command: list[str]) -> None:
    print("$ " + " ".join(command), flush=True)
    result = subprocess.run(command, cwd=ROOT)
    if result.returncode:
        sys.exit(f"failed (exit {result.returncode}): {' '.join(command)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--teacher", default="artifacts/teacher/teacher.onnx",
                        help="the acting teacher (its file)")
    parser.add_argument("--out", type=Path, default=Path("runs/partner_estimator"))
    parser.add_argument("--data", type=Path, default=Path("data/partner_estimator"),
                        help="where the rounds' datasets go (git-ignored data/)")
    parser.add_argument("--workers", type=int, default=2, help="collection workers")
    parser.add_argument("--budget-scale", type=float, default=1.0,
                        help="factor on every round's episodes (a smoke run: 0.01)")
    parser.add_argument("--episode-seconds", type=float, default=20.0,
                        help="collected episode length (s)")
    parser.add_argument("--epochs", type=int, default=None,
                        help="most training epochs per round (default: train-estimator's)")
    args = parser.parse_args()
    if not 0 < args.budget_scale <= 1:
        parser.error(f"--budget-scale {args.budget_scale}: give a factor in (0, 1]")
    check_options((("--teacher", partial(check_input_file, args.teacher, "file")),
                   ("--workers", partial(check_count, args.workers, "workers"))),
                  parser.error)
    configs = args.out / "configs"
    configs.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    for round_index in range(len(ROUNDS)):
        for kind in KINDS:
            command = collect_command(args, round_index, kind, configs)
            if (dataset(args.data, round_index, kind) / "meta" / "info.json").exists():
                command.append("--resume")  # completes a killed collection; else a no-op
            _run(command)
        if not estimator(args.out, round_index).exists():
            _run(train_command(args, round_index, configs))
    final = args.out / "estimator.onnx"
    final.write_bytes(estimator(args.out, len(ROUNDS) - 1).read_bytes())
    print(f"written: {final} ({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
