# Issue 30, factor split of team_teacher.yaml: its emergent leaders and tilt term (-20 / rad
# beyond 3 degrees) with the shipped teacher's last-stage payloads (2-12 kg).
learning_rate: 1.0e-4
torque_tracking_weight: 1.5
force_tracking_weight: 2.0
mass_range_kg: [2.0, 12.0]
intent_saturation_probability: 0.25
force_tracking_sigma: 0.05
torque_tracking_sigma: 0.05
payload_tilt_weight: -20.0
tilt_free_deg: 3.0
partner_share: 0.5
partner_stiffness_scale_range: [1.0, 32.0]
critic_warmup_iterations: 100
