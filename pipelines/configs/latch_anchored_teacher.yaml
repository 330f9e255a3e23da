# Issue 30, eleventh probe: latch_conditioned_teacher.yaml with the open robots anchored to
# the shipped teacher (a KL term on the samples whose latch is open, init_kl_scope: open),
# so the latched side learns the team while the open side keeps the shipped teacher's
# one-robot figures.
learning_rate: 1.0e-4
torque_tracking_weight: 1.5
force_tracking_weight: 2.0
mass_range_kg: [2.0, 12.0]
intent_saturation_probability: 0.25
force_tracking_sigma: 0.05
torque_tracking_sigma: 0.05
payload_tilt_weight: -10.0
tilt_free_deg: 4.0
partner_share: 0.0
partner_stiffness_scale_range: [1.0, 16.0]
critic_warmup_iterations: 25
steps_per_env: 96
save_interval: 25
init_kl_weight: 0.3
init_kl_anchor: artifacts/teacher/teacher.onnx
init_kl_scope: open
env:
  critic_payload_tilt: true
  wrench_observation: intent
  latched_wrench_observation: received
  oscillation_lowpass_s: 1.0
  latch_probability: 0.5
