# Issue 30, eighth probe: filtered_student.yaml (the 0.5 s low-pass between the estimator and
# the actor, the received-wrench estimator, the partner mix, half of each DAgger round led),
# except that its actor starts as an exact copy of the teacher's (actor_init: teacher) and
# is distilled from there.
# Teacher: artifacts/teacher/teacher.onnx.
history: 8
objective: kl
epochs: 40
round_epochs: 15
dagger_rounds: 3
dagger_episodes: 128
dagger_partner_share: 0.5
dagger_partner_stiffness_scale_range: [1.0, 32.0]
estimator_target: received
estimate_lowpass_s: 0.5
actor_init: teacher
workers: 1
eval_episodes: 0
env:
  wrench_lowpass_s: 0.5
