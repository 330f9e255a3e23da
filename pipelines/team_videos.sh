#!/bin/bash
# Team episodes, videos and path figures: bash pipelines/team_videos.sh (from the repository root;
# writes runs/teams/). A 4-robot desk episode and a 2-robot long-box one with the PAINT-8
# student, and a whole 20 s 4-robot desk episode with the damped-arm baseline.
set -euo pipefail
export MUJOCO_GL=egl
P=.venv/bin/paint-data
mkdir -p runs/teams
rm -rf runs/teams/desk4 runs/teams/long2 runs/teams/render_desk4 runs/teams/render_long2
$P collect --out runs/teams/desk4 --robots 4 --payload desk --mass 16 --policy student:artifacts/student/student.onnx --episodes 2 --sim-state --formats lerobot,mcap --json
$P render runs/teams/desk4 --episodes 0 --camera top --out runs/teams/render_desk4 --json
$P collect --out runs/teams/long2 --robots 2 --payload long --mass 8 --policy student:artifacts/student/student.onnx --episodes 2 --sim-state --formats lerobot,mcap --json
$P render runs/teams/long2 --episodes 0 --camera top --out runs/teams/render_long2 --json
.venv/bin/python - <<'PY'
from paint_data.eval.plots import plot_team_paths
from paint_data.eval.rollout import team_trajectories_from_dataset
for name, title in (("desk4", "PAINT-8 student x 4, desk, 16 kg"), ("long2", "PAINT-8 student x 2, long box, 8 kg")):
    robots = team_trajectories_from_dataset(f"runs/teams/{name}", [0])
    print(name, plot_team_paths(robots, f"runs/teams/{name}_paths.png", title=f"{title}, episode 0, ended by {robots[0].reason[0]}"))
PY
# A whole 20 s team episode: the damped-arm baseline x 4 on the desk (the student's team falls).
rm -rf runs/teams/desk4_damped runs/teams/render_desk4_damped
$P collect --out runs/teams/desk4_damped --robots 4 --payload desk --mass 16 --policy damped-arm --episodes 1 --sim-state --formats lerobot,mcap --json
$P render runs/teams/desk4_damped --episodes 0 --camera top --out runs/teams/render_desk4_damped --json
.venv/bin/python -c "
from paint_data.eval.plots import plot_team_paths
from paint_data.eval.rollout import team_trajectories_from_dataset
r = team_trajectories_from_dataset('runs/teams/desk4_damped', [0])
plot_team_paths(r, 'runs/teams/desk4_damped_paths.png', title='damped-arm x 4, desk, 16 kg, episode 0, ended by ' + r[0].reason[0])"
