# Issue 30, fifth probe (b): team_teacher.yaml (the second probe's leaders, 2-16 kg payloads
# and -20 / rad beyond 3 degrees) with the payload's tilt in the critic's observation.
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
critic_warmup_iterations: 100
env:
  critic_payload_tilt: true
