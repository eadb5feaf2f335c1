"""The rest criterion (pardem.analysis.rest): a streak of frames below the threshold
that spans the holding time."""
from pardem.analysis.rest import RestMonitor


def test_rest_needs_every_frame_of_the_holding_time_below_the_threshold():
    monitor = RestMonitor(threshold=1e-6, hold=0.06)
    frames = [(0.00, 5e-6), (0.02, 5e-7), (0.04, 5e-7), (0.06, 2e-6),  # streak broken
              (0.08, 1e-7), (0.10, 1e-7), (0.12, 1e-7), (0.14, 1e-7)]
    verdicts = [monitor.update(t, e) for t, e in frames]
    # the streak starting at 0.08 spans 0.06 s at 0.14, not before
    assert verdicts == [False] * 7 + [True]
    assert monitor.below_since == 0.08 and monitor.latest == 1e-7


def test_a_frame_at_the_threshold_is_not_below_it():
    monitor = RestMonitor(threshold=1e-6, hold=0.0)
    assert not monitor.update(0.0, 1e-6)
    assert monitor.update(0.01, 0.99e-6)  # hold 0: one frame below suffices


def test_frame_times_from_step_counts_meet_the_holding_time():
    # t = steps x dt is not an exact decimal: 6000 x 1e-5 - 0 falls short of 0.06 by 1e-17
    monitor = RestMonitor(threshold=1.0, hold=0.06)
    monitor.update(2000 * 1e-5, 0.0)
    assert monitor.update(8000 * 1e-5, 0.0)
