"""Torch networks shared by training and the file formats: MLPs, the wrench network, the
student actor, the exported policy module, and the closed-form Gaussian KL."""
