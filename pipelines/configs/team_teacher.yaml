# Issue 30, second probe: the stiff-partner continuation (stiff_partners_teacher.yaml) with the
# payload tilt held tighter (the first probe tilted 6.3-6.9 degrees after 1,000 iterations),
# heavier payloads (a robot of a team of 2-4 carries up to 14 kg of 28) and half the
# environments led by the emergent leaders up to a teammate's stiffness.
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
