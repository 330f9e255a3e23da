# Issue 30, sixth probe: team_teacher.yaml (the second probe's leaders, 2-16 kg payloads, -20
# / rad beyond 3 degrees) with one robot's teacher reading the wrench through its own grasp
# (wrench_observation: received), the quantity a team robot's wrench is, instead of the
# partner's intent; continued from the second probe's 1,000-iteration teacher.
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
  wrench_observation: received
