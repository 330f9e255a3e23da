# The deployment settings of artifacts/teacher/latch_aware/teacher.onnx (MODEL_CARD.md):
# the analytic estimate (--estimator analytic:4) through a 0.25 s low-pass, and the
# oscillation latch that slows it to 1 s and sets the teacher's wrench_latched input.
env:
  wrench_lowpass_s: 0.25
  oscillation_lowpass_s: 1.0
