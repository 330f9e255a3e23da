# Issue 30, factor split of team_teacher.yaml: its emergent leaders and heavier payloads
# (2-16 kg) with the shipped teacher's last-stage tilt term (-10 / rad beyond 4 degrees).
learning_rate: 1.0e-4
torque_tracking_weight: 1.5
force_tracking_weight: 2.0
mass_range_kg: [2.0, 16.0]
intent_saturation_probability: 0.25
force_tracking_sigma: 0.05
torque_tracking_sigma: 0.05
payload_tilt_weight: -10.0
tilt_free_deg: 4.0
partner_share: 0.5
partner_stiffness_scale_range: [1.0, 32.0]
critic_warmup_iterations: 100
