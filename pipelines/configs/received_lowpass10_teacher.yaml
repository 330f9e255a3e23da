# Issue 30, ninth probe: shipped_stage_received.yaml with the received wrench read through the
# environment's low-pass (wrench_lowpass_s), the input of the analytic estimate in the loop.
# Sixth probe's header: shipped_stage_batch4.yaml (the shipped stage, the tilt in the critic,
# 96-step rollouts) with the teacher reading the wrench through its own grasp
# (wrench_observation: received) instead of the partner's intent: does Table II survive the
# grasp's own dynamics in the observation, and do teams, whose robots read that wrench, come
# with it?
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
env:
  critic_payload_tilt: true
  wrench_observation: received
  wrench_lowpass_s: 1.0
