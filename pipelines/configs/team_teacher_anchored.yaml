# Issue 30, seventh probe: team_teacher.yaml continued from the team teacher
# (--init-teacher runs/probe/team_teacher/teacher.onnx) with a KL anchor to the shipped
# teacher in the environments no leader holds (flat and rough, the scripted partner of
# Table II): the led half learns the teams freely, the rest is pulled back to the shipped
# teacher's tracking.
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
init_kl_weight: 0.01
init_kl_anchor: artifacts/teacher/teacher.onnx
init_kl_scope: unled
