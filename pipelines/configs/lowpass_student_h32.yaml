# Issue 30, seventh probe: lowpass_student.yaml with 32 frames of history (0.64 s) instead
# of 8. A student of the shipped teacher reading its wrench through a 0.5 s low-pass
# (env.wrench_lowpass_s), on the partner mix with weight shares collected by that teacher
# (pipelines/partner_mix.sh ... 0.5), its jointly trained estimator learning the
# wrench through its own grasp, half of each DAgger round led by the emergent leaders at
# impedance x 1-32. Teacher: artifacts/teacher/teacher.onnx.
history: 32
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
env:
  wrench_lowpass_s: 0.5
