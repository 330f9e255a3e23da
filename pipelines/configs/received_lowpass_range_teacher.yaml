# Issue 30, tenth probe: received_lowpass10_teacher.yaml with each episode's low-pass time
# constant drawn from 0.25-1 s (wrench_lowpass_range_s) and the oscillation latch at 1 s: one
# teacher for the fast low-pass a robot keeps alone and the slow one it latches to in a team.
# Ninth probe's header: shipped_stage_received.yaml with the received wrench read through the
# environment's low-pass (wrench_lowpass_s), the input of the analytic estimate in the loop.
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
  wrench_lowpass_s: 0.25
  wrench_lowpass_range_s: [0.25, 1.0]
  oscillation_lowpass_s: 1.0
