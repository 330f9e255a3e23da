# Issue 30, sixth probe: a student of the team teacher (--teacher
# runs/probe/team_teacher/teacher.onnx) on the partner mix with weight shares (docs/teams.md),
# its jointly trained estimator learning the wrench through its own grasp, half of each
# DAgger round led by the emergent leaders at impedance x 1-32.
history: 8
objective: kl
epochs: 40
round_epochs: 15
dagger_rounds: 3
dagger_episodes: 128
dagger_partner_share: 0.5
dagger_partner_stiffness_scale_range: [1.0, 32.0]
estimator_target: received
workers: 2
eval_episodes: 0
