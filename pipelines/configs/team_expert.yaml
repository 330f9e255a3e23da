# Issue 30, sixth probe: the team teacher (team_teacher.yaml after 1,000 iterations) continued
# as the partner expert of a gated teacher (gated_student.yaml): every flat environment led by
# the emergent leaders up to a teammate's stiffness (the quarter on rough ground stays
# scripted: rough_share 0.25 and partner_share are exclusive), so it sees 1.5 times the led
# experience of an iteration of team_teacher.yaml. Its Table II is no longer its job: the
# shipped teacher labels the scripted partner.
learning_rate: 1.0e-4
torque_tracking_weight: 1.5
force_tracking_weight: 2.0
mass_range_kg: [2.0, 16.0]
intent_saturation_probability: 0.25
force_tracking_sigma: 0.05
torque_tracking_sigma: 0.05
payload_tilt_weight: -20.0
tilt_free_deg: 3.0
partner_share: 0.75
partner_stiffness_scale_range: [1.0, 32.0]
critic_warmup_iterations: 100
