# Issue 30, fourth probe: team_teacher.yaml with a quarter of the environments (not half) led
# by the emergent leaders up to a teammate's stiffness: does the Table II tracking the teams
# cost (0.07 -> 0.09-0.11 m/s after 1,000 iterations at 0.5) shrink with the share, and do
# the teams hold?
learning_rate: 1.0e-4
torque_tracking_weight: 1.5
force_tracking_weight: 2.0
mass_range_kg: [2.0, 16.0]
intent_saturation_probability: 0.25
force_tracking_sigma: 0.05
torque_tracking_sigma: 0.05
payload_tilt_weight: -20.0
tilt_free_deg: 3.0
partner_share: 0.25
partner_stiffness_scale_range: [1.0, 32.0]
critic_warmup_iterations: 100
