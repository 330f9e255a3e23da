"""File formats of trained models: ONNX graphs carrying a JSON spec in their metadata.

``policy_file`` (a policy's actor and :class:`~paint_data.formats.policy_file.PolicySpec`),
``estimator_file`` (an intent estimator and its spec), ``onnx_spec`` (the shared export and
metadata reading). Every spec embeds the embodiment contract it was made for
(:mod:`paint_data.sim.embodiment`); files without one load as the ``arm`` embodiment.
"""
