# Issue 30, seventh probe: received_student.yaml with its DAgger rounds on the team teacher's
# training payloads (2-16 kg, a robot of a team of 2-4 carries up to 14 kg of 28) instead of the
# environment's 0-10 kg, and a fourth round. Teacher: runs/probe/team_teacher/teacher.onnx.
history: 8
objective: kl
epochs: 40
round_epochs: 15
dagger_rounds: 4
dagger_episodes: 128
dagger_partner_share: 0.5
dagger_partner_stiffness_scale_range: [1.0, 32.0]
estimator_target: received
workers: 2
eval_episodes: 0
env:
  mass_range_kg: [2.0, 16.0]
