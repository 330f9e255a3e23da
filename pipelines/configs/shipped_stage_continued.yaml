# Issue 30, control: the shipped teacher's last stage (pipelines/level_teacher.py, tilt_band)
# continued unchanged for 1,000 iterations from the shipped file (a fresh critic, warmed up
# 100 iterations): does the continuation itself cost Table II tracking?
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
critic_warmup_iterations: 100
