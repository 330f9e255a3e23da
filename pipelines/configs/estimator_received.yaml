# Issue 30, sixth probe: an estimator that learns the wrench through the robot's own grasp
# in every dataset, not the partner's intent (`paint-data train-estimator --config THIS`).
target: received
