"""RollingBuffer: window, decimation, gaps, resets and the bytes bound of one update."""

import numpy as np
import pytest

from web_ui.plot_buffer import PlotBufferError, RollingBuffer, bytes_per_update


def test_window_is_in_seconds_before_newest():
    b = RollingBuffer(2, window=5.0, capacity=1000, max_points=1000)
    for k in range(300):  # 30 s at 10 Hz
        t = 0.1 * k
        b.append(t, [t, 2 * t])
    x, y0, y1 = b.view()
    assert x[-1] == 0.0 and x[0] >= -5.0 - 1e-9
    assert x[0] == pytest.approx(-5.0)  # 51 samples: -5.0 .. 0.0
    assert np.all(np.diff(x) > 0)
    np.testing.assert_allclose(y0, x + 29.9, atol=1e-9)
    np.testing.assert_allclose(y1, 2 * y0, atol=1e-9)


def test_decimation_bounds_points_and_keeps_newest():
    b = RollingBuffer(1, window=10.0, capacity=4096, max_points=150)
    for k in range(3000):  # 10 s at 300 Hz
        b.append(k / 300.0, [float(k)])
    x, y = b.view()
    assert len(x) == 150 and y[-1] == 2999.0 and x[-1] == 0.0
    assert x[0] == pytest.approx(-2999 / 300)  # the oldest sample, t = 0
    assert bytes_per_update(1, len(x)) == 2 * 150 * 8


def test_ring_overwrites_oldest():
    b = RollingBuffer(1, window=100.0, capacity=8, max_points=100)
    for k in range(20):
        b.append(float(k), [float(k)])
    x, y = b.view()
    np.testing.assert_array_equal(y, np.arange(12, 20, dtype=float))
    assert len(b) == 8


def test_none_is_a_gap_and_time_going_back_clears():
    b = RollingBuffer(2, window=10.0)
    b.append(1.0, [1.0, None])
    b.append(1.0, [5.0, 5.0])  # same time: ignored
    b.append(2.0, [2.0, 3.0])
    x, y0, y1 = b.view()
    assert np.isnan(y1[0]) and y0.tolist() == [1.0, 2.0]
    b.append(0.5, [9.0, 9.0])  # a reset / a new engine restarts the clock
    x, y0, _ = b.view()
    assert x.tolist() == [0.0] and y0.tolist() == [9.0]


def test_bad_arguments():
    with pytest.raises(PlotBufferError):
        RollingBuffer(0)
    with pytest.raises(PlotBufferError):
        RollingBuffer(1, window=0.0)
    b = RollingBuffer(2)
    with pytest.raises(PlotBufferError, match="expected 2"):
        b.append(0.0, [1.0])
    assert all(len(a) == 0 for a in b.view())
