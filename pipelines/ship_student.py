"""Ship a Table II PAINT student and the estimator it embeds, with model cards, from a
``pipelines/table2.py`` run (the numbers on the cards are that run's, on the Table II seeds).

    python pipelines/ship_student.py --table2 runs/table2_legs --method paint_8 --embodiment legs

Copies ``<table2>/<method>/student.onnx`` to ``artifacts/<embodiment>/student/`` and the
jointly trained estimator (``estimator.onnx``, Eq. 8) to ``artifacts/<embodiment>/estimator/``
(``artifacts/student/`` and ``artifacts/estimator/`` for the arm only with ``--embodiment arm
--force``: the first arm files had their own recipes, archived in ``artifacts/*/v1/``), and
writes a card for each:
what the file reads and outputs, the commands that reproduce it, and its closed-loop Table II
row beside the run's other methods.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
from pathlib import Path

from paint_data.eval.paper import PAPER_METHOD_NAMES
from paint_data.formats.estimator_file import read_estimator_spec
from paint_data.formats.policy_file import file_sha256, read_spec

ROOT = Path(__file__).resolve().parent.parent
ROWS = (("lin_tracking_error", "lin. tracking (m/s)"),
        ("ang_tracking_error", "ang. tracking (rad/s)"),
        ("force_est_error", "online estimator, force (N)"),
        ("torque_est_error", "online estimator, torque (N·m)"),
        ("ee_force", "E.E. force (N)"), ("ee_torque", "E.E. torque (N·m)"),
        ("intent_alignment", "intent alignment"), ("fall_rate", "fall rate"),
        ("payload_tilt_deg", "payload tilt (deg)"))
FRAMES = {"arm": "arm q (6, rad), arm q̇ (6, rad/s) and the previous arm command (6, rad)",
          "legs": "leg q (12, rad), leg q̇ (12, rad/s) and the LL's previous leg targets (12, rad)"}


def _cells(result: dict, metric: str) -> str:
    values = [result["per_mass"][m].get(metric) for m in ("2", "4", "8")]
    return " / ".join("—" if v is None else f"{v:.3f}" for v in values)


def comparison(results: dict, shipped: str) -> str:
    """Markdown: every method of the run, the shipped one first."""
    methods = [shipped] + [m for m in results if m != shipped]
    names = [PAPER_METHOD_NAMES.get(m, m) + (" (this file)" if m == shipped else "")
             for m in methods]
    lines = ["| metric (2 / 4 / 8 kg) | " + " | ".join(names) + " |",
             "|---" * (len(methods) + 1) + "|"]
    for metric, label in ROWS:
        lines.append(f"| {label} | " + " | ".join(_cells(results[m], metric) for m in methods)
                     + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table2", type=Path, required=True, help="a pipelines/table2.py run")
    parser.add_argument("--method", default="paint_8", help="the PAINT row to ship")
    parser.add_argument("--embodiment", choices=("arm", "legs"), default="legs")
    parser.add_argument("--force", action="store_true",
                        help="with --embodiment arm: replace artifacts/student and estimator")
    args = parser.parse_args()
    summary = args.table2 / "table2.json"
    if not summary.exists():
        parser.error(f"--table2 {args.table2} holds no table2.json; run pipelines/table2.py")
    results = json.loads(summary.read_text())["results"]
    if args.method not in results or not args.method.startswith("paint_"):
        parser.error(f"--method {args.method!r}: the run's PAINT rows are "
                     f"{', '.join(m for m in results if m.startswith('paint_'))}")
    if args.embodiment == "arm" and not args.force:
        parser.error("the arm's student and estimator have their own recipes; pass --force "
                     "to replace them")
    run = args.table2 / args.method
    student, estimator = run / "student.onnx", run / "estimator.onnx"
    spec = read_spec(student)
    if spec.embodiment.name != args.embodiment:
        parser.error(f"{student} was made for the {spec.embodiment.name!r} embodiment, not "
                     f"{args.embodiment!r}")
    base = ROOT / "artifacts" / (args.embodiment if args.embodiment != "arm" else "")
    folders = {"student": base / "student", "estimator": base / "estimator"}
    for folder in folders.values():
        folder.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(student, folders["student"] / "student.onnx")
    shutil.copyfile(estimator, folders["estimator"] / "estimator.onnx")
    if (run / "curve.png").exists():
        shutil.copyfile(run / "curve.png", folders["student"] / "learning_curve.png")
    config = json.loads((run / "metrics.json").read_text())["config"]
    table2_command = (f"python pipelines/table2.py --dataset {config['dataset']} --teacher "
                      f"{config['teacher']} --embodiment {args.embodiment} --out {args.table2}")
    ship = (f"python pipelines/ship_student.py --table2 {args.table2} --method {args.method} "
            f"--embodiment {args.embodiment}{' --force' if args.embodiment == 'arm' else ''}")
    h = spec.history
    shipped_student = os.path.relpath(folders["student"] / "student.onnx", ROOT)
    shipped_estimator = os.path.relpath(folders["estimator"] / "estimator.onnx", ROOT)
    est_spec = read_estimator_spec(folders["estimator"] / "estimator.onnx")
    name = PAPER_METHOD_NAMES.get(args.method, args.method)
    legs = args.embodiment == "legs"
    where = (" in a `--embodiment legs` environment (the arm environment refuses it, with the "
             "reason)") if legs else ""
    table = comparison(results, args.method)
    collect = (f"paint-data collect{' --embodiment legs' if legs else ''} --out "
               f"{config['dataset']} \\\n    --policy teacher:{config['teacher']} "
               "--episodes 512 --workers 2 --formats lerobot --seed 1")
    rounds = config["dagger_rounds"]
    card_path = os.path.relpath(folders["student"] / "MODEL_CARD.md", ROOT)
    dataset_note = (f"`{config['dataset']}`: 512 teacher episodes (20 s, ramp-hold-ramp, "
                    "0-10 kg) recorded with")
    student_card = f"""# {name} student, `{args.embodiment}` embodiment (deployable: o_trans only)

`student.onnx` (sha256 `{file_sha256(folders['student'] / 'student.onnx')}`): one graph
holding the intent estimator (MLP, trained jointly with the actor, Eq. 8; the same weights as
`{shipped_estimator}`) and the actor MLP (128, 128, 128) on [o_trans, estimate]; input
`policy` = o_trans, H = {h} frames of {FRAMES[args.embodiment]} ({spec.inputs['policy']}
values); output the Gaussian `action_mean`, `action_std` over the normalised
{spec.action_dim}-dim HL action. It reads no privileged input. Load it with
`--policy student:{shipped_student}`{where}.

## Reproduce (2-core machine)

```bash
{collect}
# offline KL to the teacher's stored Gaussian, estimator trained jointly, then
# {rounds} DAgger rounds of {config['dagger_episodes']} episodes (student acts, teacher labels)
{table2_command}
{ship}
```

Trained on {dataset_note} `{config['teacher']}`.

## Closed-loop evaluation (Table II seeds, 64 episodes per mass)

`pipelines/table2.py` evaluates every method on the same 64 episodes per mass (20 s
ramp-hold-ramp, flat, short box); the PAINT rows' estimators only observe, so their online
error is reported while the student acts on its own estimate inside the graph:

{table}

Admittance and the teacher read the true wrench (reference rows). The README's
"{'Cross-embodiment' if legs else 'Student and baselines'}" section discusses the table.
"""
    (folders["student"] / "MODEL_CARD.md").write_text(student_card)
    h_est = est_spec.history
    estimator_card = f"""# Intent estimator, `{args.embodiment}` embodiment (MLP, H = {h_est})

`estimator.onnx` (sha256 `{file_sha256(folders['estimator'] / 'estimator.onnx')}`): the estimator
inside `{shipped_student}`, trained jointly with it (Eq. 8: supervised on the true wrench,
through the student's KL loss); input `o_trans` (n, {est_spec.history * est_spec.frame_dim}) =
{h_est} frames (oldest first) of {FRAMES[args.embodiment]}, exactly the
environment's `policy` observation; output `wrench` (n, 3) = Fx, Fy (N), τz (N·m) in the
heading frame. Load it with `--estimator {shipped_estimator}` (`eval`, `collect`,
`saliency`){where}.

## Reproduce

The student's commands (`{card_path}`); this file is `{run / 'estimator.onnx'}` of that
run.

## Online error on the student's own rollouts (Table II seeds, 64 episodes per mass)

{name}'s rows "online estimator" in the student card: force
{_cells(results[args.method], 'force_est_error')} N, torque
{_cells(results[args.method], 'torque_est_error')} N·m at 2 / 4 / 8 kg. Which joints it reads, and
with what lag: `paint-data saliency --estimator {shipped_estimator}` (README, "Saliency" and
"Cross-embodiment").
"""
    (folders["estimator"] / "MODEL_CARD.md").write_text(estimator_card)
    print(student_card)
    print(estimator_card)


if __name__ == "__main__":
    main()
