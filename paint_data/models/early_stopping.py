"""Early stopping on a validation score, keeping the best weights (lower is better)."""

from __future__ import annotations

import math

__all__ = ["EarlyStopping"]


class EarlyStopping:
    """Track the best score of ``module`` and say when ``patience`` epochs brought nothing.

        stopper = EarlyStopping(patience=8)
        for epoch in ...:
            if stopper.update(val_loss, net, epoch):
                break
        stopper.restore(net)        # the best epoch's weights; stopper.best_epoch
    """

    def __init__(self, patience: int):
        self.patience, self.best, self.best_epoch, self.waited = patience, math.inf, 0, 0
        self._state = None

    def update(self, score: float, module, epoch: int) -> bool:
        """Record epoch ``epoch``'s ``score``; True when training should stop."""
        if score < self.best:
            self.best, self.best_epoch, self.waited = score, epoch, 0
            self._state = {k: v.clone() for k, v in module.state_dict().items()}
            return False
        self.waited += 1
        return self.waited >= self.patience

    def restore(self, module) -> None:
        if self._state is not None:
            module.load_state_dict(self._state)
