# Issue 30, sixth probe: one robot's teacher reads the wrench through its own grasp (the
# evaluation of a teacher trained with wrench_observation: received, e.g.
# team_teacher_received.yaml: `paint-data eval --config THIS --policy teacher:FILE`).
env:
  wrench_observation: received
