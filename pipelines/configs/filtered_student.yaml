# Issue 30, eighth probe: a *filtered* student (estimate_lowpass_s, docs/teams.md). The seventh
# probe's lowpass_student with the same 0.5 s low-pass between its estimator and its actor:
# state it carries from step to step, so it needs no environment setting where it is used. Its
# teacher (artifacts/teacher/teacher.onnx) reads its wrench through that low-pass
# (env.wrench_lowpass_s) in the partner-mix sets (pipelines/partner_mix.sh ... 0.5) and in the
# DAgger rounds it labels; the jointly trained estimator learns the wrench through the robot's
# own grasp; half of each DAgger round is led by the emergent leaders at impedance x 1-32.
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
workers: 2
eval_episodes: 0
env:
  wrench_lowpass_s: 0.5
