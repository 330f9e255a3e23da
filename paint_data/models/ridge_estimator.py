"""Linear baseline: ridge regression (scikit-learn) from the same o_trans windows.

Inputs are standardised with training statistics, targets regressed jointly; the fitted map is
folded into a :class:`~paint_data.networks.mlp.WrenchNet` with a linear body so the
exported file loads exactly like the MLP's.

    estimator = RidgeEstimator(history=8, alpha=1.0).fit(x_train, y_train)
"""

from __future__ import annotations

import numpy as np
import torch
from sklearn.linear_model import Ridge

from paint_data.errors import ConfigError
from paint_data.models.mlp_estimator import WrenchNetEstimator, input_statistics
from paint_data.networks.mlp import WrenchNet

__all__ = ["RidgeEstimator"]


class RidgeEstimator(WrenchNetEstimator):
    """Ridge regression intent estimator.

    Args:
        history: H, frames per input window.
        alpha: L2 penalty on the standardised inputs.
        embodiment: whose o_trans frame the windows hold (``arm`` or ``legs``).

    Attributes (after ``fit``):
        model_: the fitted ``sklearn.linear_model.Ridge``; ``net_``: the same map as a
        ``WrenchNet`` (for export).
    """

    kind = "ridge"

    def __init__(self, history: int = 8, alpha: float = 1.0, embodiment: str = "arm"):
        self._check_history(history)
        self._set_embodiment(embodiment)
        if alpha < 0:
            raise ConfigError(f"ridge alpha must be >= 0, got {alpha}")
        self.history, self.alpha = history, alpha

    def fit(self, x, y: np.ndarray, x_val=None, y_val=None, progress=None) -> RidgeEstimator:
        """Fit on (n, H, frame_dim) windows and (n, 3) wrenches (validation data is not
        used)."""
        self._check_windows(x)
        y = np.asarray(y, dtype=np.float64)
        in_mean, in_std, out_mean, out_std = input_statistics(x, y)
        flat = (np.asarray(x, dtype=np.float64).reshape(len(x), -1) - in_mean) / in_std
        self.model_ = Ridge(alpha=self.alpha).fit(flat, (y - out_mean) / out_std)
        body = torch.nn.Linear(flat.shape[1], 3)
        with torch.no_grad():
            body.weight.copy_(torch.as_tensor(self.model_.coef_, dtype=torch.float32))
            body.bias.copy_(torch.as_tensor(self.model_.intercept_, dtype=torch.float32))
        self.net_ = WrenchNet(body, in_mean, in_std, out_mean, out_std,
                              frame_dim=self.embodiment.frame_dim).eval()
        return self
