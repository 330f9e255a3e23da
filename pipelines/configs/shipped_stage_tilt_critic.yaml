# Issue 30, fifth probe (a): shipped_stage_continued.yaml with the payload's tilt in the critic's
# observation. Continued from the file, the shipped stage loses its return through a tilt that
# grows past the free band while tracking stays; the critic has never seen the tilt it is paid
# for. Does a critic that sees it hold the shipped teacher's Table II?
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
env:
  critic_payload_tilt: true
