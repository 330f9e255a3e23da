"""The wrench low-pass and its oscillation latch (paint_data.lowpass.WrenchFilter)."""

import numpy as np

from paint_data.lowpass import WrenchFilter, cascade_step, lowpass_gain

DT = 0.02


def _fixed(x: np.ndarray, tau: float, order: int = 1) -> np.ndarray:
    """(T, rows, 3) the plain cascade of time constant ``tau`` over (T, rows, 3) ``x``."""
    stages, out = np.zeros((x.shape[1], order, 3)), []
    for t in range(len(x)):
        out.append(cascade_step(stages, x[t], lowpass_gain(tau, DT), start=t == 0).copy())
    return np.array(out)


def _inputs(steps: int = 150) -> np.ndarray:
    """Row 0 a smooth 40 N ramp (a partner's push); row 1 the same plus a 10 Hz, 40 N
    oscillation (a teammate's through a rigid payload)."""
    t = np.arange(steps) * DT
    x = np.zeros((steps, 2, 3))
    x[:, :, 0] = np.minimum(t, 1.0)[:, None] * 40.0
    x[:, 1, 1] = 40.0 * np.sin(2 * np.pi * 10.0 * t)
    return x


def test_a_filter_without_latch_is_the_cascade_with_one_time_constant_per_row():
    x = _inputs()
    filt = WrenchFilter(2, DT, 0.25, order=2)
    filt.time_constant_s[1] = 1.0
    shown = np.array([filt.step(x[t], start=t == 0) for t in range(len(x))])
    np.testing.assert_allclose(shown[:, :1], _fixed(x[:, :1], 0.25, 2))
    np.testing.assert_allclose(shown[:, 1:], _fixed(x[:, 1:], 1.0, 2))
    assert not filt.latched.any() and filt.latched_stages is None


def test_the_oscillating_row_latches_and_then_shows_the_slow_filter_run_from_its_start():
    x = _inputs()
    filt = WrenchFilter(2, DT, 0.25, latched_s=1.0, threshold_n=20.0)
    shown, latched = [], []
    for t in range(len(x)):
        shown.append(filt.step(x[t], start=t == 0))
        latched.append(filt.latched.copy())
    shown, latched = np.array(shown), np.array(latched)
    fast, slow = _fixed(x, 0.25), _fixed(x, 1.0)
    assert not latched[:, 0].any()  # the smooth push stays fast
    np.testing.assert_allclose(shown[:, 0], fast[:, 0])
    first = int(np.argmax(latched[:, 1]))
    assert latched[-1, 1] and 0 < first * DT < 1.0  # the oscillation latches within a second
    assert latched[first:, 1].all()  # and stays latched for the episode
    np.testing.assert_allclose(shown[:first, 1], fast[:first, 1])
    np.testing.assert_allclose(shown[first:, 1], slow[first:, 1])
    assert filt.oscillation_n[1] > 20.0 > filt.oscillation_n[0]
    # a new episode of row 1 alone (index rows) releases its latch and restarts it at x
    before = filt.shown[0].copy()
    out = filt.step(x[0, 1:], rows=np.array([1]), start=True)
    np.testing.assert_allclose(out, x[0, 1:])
    assert not filt.latched[1] and filt.oscillation_n[1] == 0.0
    np.testing.assert_array_equal(filt.shown[0], before)  # row 0 untouched


def test_a_row_may_start_its_episode_latched():
    x = _inputs()
    filt = WrenchFilter(2, DT, 0.25, latched_s=1.0, threshold_n=1e6)
    shown = [filt.step(x[0], start=True, start_latched=np.array([False, True]))]
    shown += [filt.step(x[t]) for t in range(1, len(x))]
    shown = np.array(shown)
    assert filt.latched.tolist() == [False, True]  # it stays so, the threshold out of reach
    np.testing.assert_allclose(shown[:, 0], _fixed(x, 0.25)[:, 0])
    np.testing.assert_allclose(shown[:, 1], _fixed(x, 1.0)[:, 1])


def test_a_second_reading_feeds_the_latch_and_the_latched_cascade():
    """``latched_x``: the detector and the latched cascade read it; the open cascade reads
    ``x``. Row 1's ``x`` is calm, its second reading rings: it latches and shows the slow
    filter of the second reading; row 0 (both calm) shows ``x``'s fast filter."""
    x = _inputs()
    calm = x.copy()
    calm[:, 1, 1] = 0.0
    second = x + 3.0  # row 0: calm, offset; row 1: rings
    filt = WrenchFilter(2, DT, 0.25, latched_s=1.0, threshold_n=20.0)
    shown = np.array([filt.step(calm[t], start=t == 0, latched_x=second[t])
                      for t in range(len(x))])
    assert filt.latched.tolist() == [False, True]
    np.testing.assert_allclose(shown[:, 0], _fixed(calm, 0.25)[:, 0])
    np.testing.assert_allclose(shown[-20:, 1], _fixed(second, 1.0)[-20:, 1])
    # without the second reading the calm row 1 stays open
    plain = WrenchFilter(2, DT, 0.25, latched_s=1.0, threshold_n=20.0)
    for t in range(len(x)):
        plain.step(calm[t], start=t == 0)
    assert not plain.latched.any()
