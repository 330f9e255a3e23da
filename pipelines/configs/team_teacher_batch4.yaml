# Issue 30, fifth probe (c): team_teacher.yaml (the second probe's leaders, 2-16 kg payloads
# and -20 / rad beyond 3 degrees) with the payload's tilt in the critic's observation and
# rollouts four times as long (96 steps per environment; 250 iterations see the environment
# steps of 1,000 at 24), as shipped_stage_batch4.yaml does for the shipped stage.
learning_rate: 1.0e-4
torque_tracking_weight: 1.5
force_tracking_weight: 2.0
mass_range_kg: [2.0, 16.0]
intent_saturation_probability: 0.25
force_tracking_sigma: 0.05
torque_tracking_sigma: 0.05
payload_tilt_weight: -20.0
tilt_free_deg: 3.0
partner_share: 0.5
partner_stiffness_scale_range: [1.0, 32.0]
critic_warmup_iterations: 25
steps_per_env: 96
save_interval: 25
env:
  critic_payload_tilt: true
