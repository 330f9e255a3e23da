# The deployment of the family in artifacts/family/ (MODEL_CARD.md): one file for
# `paint-data eval --config` and `paint-data collect --config`, every robot of a team the same.
# - policy: the latched pair of the shipped level teacher (the robot alone) and the
#   latch-aware teacher (once the oscillation latch trips: the robot is locked to teammates);
# - estimator: the partner-trained MLP estimator (o_trans -> Fx, Fy, tau_z), seen through a
#   0.1 s low-pass while the latch is open;
# - latched_estimator: the paper's analytic estimate (Eq. 3-4), which the latch watches and
#   which drives the robot, through the 1 s low-pass, once the latch has tripped.
policy: teacher:artifacts/family/teacher.onnx
estimator: artifacts/family/estimator.onnx
latched_estimator: analytic:4
env:
  wrench_lowpass_s: 0.1
  oscillation_lowpass_s: 1.0
