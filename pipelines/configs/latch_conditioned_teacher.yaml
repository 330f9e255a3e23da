# Issue 30, eleventh probe: one teacher for both sides of the oscillation latch. Half of the
# episodes start latched (latch_probability): the actor reads wrench_latched, and a latched
# robot reads the wrench through its own grasp via the 1 s low-pass (what received_lowpass10
# was trained on); an open one reads the partner's intent at once (what the shipped teacher
# was trained on). The other fields are received_lowpass10_teacher.yaml's (the shipped
# stage's rewards, the tilt in the critic, 96-step rollouts).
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
critic_warmup_iterations: 25
steps_per_env: 96
save_interval: 25
env:
  critic_payload_tilt: true
  wrench_observation: intent
  latched_wrench_observation: received
  oscillation_lowpass_s: 1.0
  latch_probability: 0.5
