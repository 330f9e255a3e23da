"""The learning curve of a PPO run, read back from its TensorBoard logs."""

from __future__ import annotations

from pathlib import Path

from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from paint_data.eval.plots import plt

__all__ = ["plot_learning_curve"]


def plot_learning_curve(log_dir: Path, path: Path) -> Path | None:
    """PNG of the mean episode return and each reward term over iterations.

    Args:
        log_dir: the run directory rsl_rl's TensorBoard logger wrote to.
        path: the PNG to write.

    Returns:
        ``path``, or None when the logs hold no ``Train/mean_reward`` (nothing to plot).
    """
    accumulator = EventAccumulator(str(log_dir))
    accumulator.Reload()
    tags = accumulator.Tags().get("scalars", [])
    if "Train/mean_reward" not in tags:
        return None
    terms = [t for t in tags if "/reward/" in t]
    columns = 3
    rows = (len(terms) + 1 + columns - 1) // columns
    fig, axes = plt.subplots(rows, columns, figsize=(4 * columns, 2.8 * rows),
                             constrained_layout=True, squeeze=False)
    panels = [("Train/mean_reward", "mean episode return")] + [
        (t, t.split("/reward/")[-1] + " (per step)") for t in terms]
    for ax, (tag, title) in zip(axes.flat, panels):
        events = accumulator.Scalars(tag)
        ax.plot([e.step for e in events], [e.value for e in events], lw=1)
        ax.set(title=title, xlabel="iteration")
    for ax in list(axes.flat)[len(panels):]:
        ax.axis("off")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
