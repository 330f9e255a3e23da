# Issue 30, fifth probe (b): shipped_stage_tilt_critic.yaml with rollouts four times as long
# (96 steps per environment, so each of PPO's minibatches holds 1,536 samples, not 384): run
# for 250 iterations it sees the same environment steps as 1,000 at 24. With the tilt in the
# critic the continuation still loses its tracking return with nothing to trade it for, as a
# policy does whose updates are mostly noise near an optimum; four times the batch quarters
# that noise's variance.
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
