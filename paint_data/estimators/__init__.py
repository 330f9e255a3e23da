"""Estimators that need no training data: the paper's analytic model (Eq. 3-4). Below
``models`` and ``policies``, which both run them."""
