"""Deviation and effort metrics of a run (results.metrics): distance from the track, time
off track, control travel, against closed forms."""

import math

import numpy as np
import pytest

from morphnav.results.metrics import (
    ON_TRACK_TOLERANCE,
    back_on_track_time,
    control_travel,
    off_track_time,
    track_distance,
)


def test_track_distance_is_the_3d_distance_from_the_track():
    # a 3-4-5 offset at every sample, and one NaN sample ignored
    cross = np.array([3.0, -3.0, 0.0, np.nan])
    vert = np.array([4.0, -4.0, 0.0, 1.0])
    d = track_distance(cross, vert)
    assert d["max_track_distance_m"] == pytest.approx(5.0)
    assert d["rms_track_distance_m"] == pytest.approx(math.sqrt((25 + 25 + 0) / 3))
    assert track_distance([np.nan], [np.nan]) == {"max_track_distance_m": None,
                                                   "rms_track_distance_m": None}


def test_rms_of_a_sine_deviation_is_its_amplitude_over_root_two():
    t = np.linspace(0.0, 10.0, 10001)
    cross = 20.0 * np.sin(2 * np.pi * t / 5.0)
    d = track_distance(cross, np.zeros_like(t))
    assert d["rms_track_distance_m"] == pytest.approx(20.0 / math.sqrt(2), rel=1e-3)
    assert d["max_track_distance_m"] == pytest.approx(20.0, rel=1e-6)


def test_time_off_track_holds_each_sample_to_the_next():
    t = np.arange(0.0, 6.0)  # 0 .. 5 s
    cross = np.array([0.0, 6.0, 6.0, 0.0, 0.0, 9.0])
    vert = np.array([0.0, 0.0, 0.0, -5.0, 0.0, 0.0])
    # off at 1, 2 (cross), 3 (vertical at the tolerance), 5 (last: no interval after it)
    assert off_track_time(t, cross, vert) == pytest.approx(3.0)
    assert off_track_time(t, np.zeros(6), np.zeros(6)) == 0.0
    assert off_track_time([], [], []) is None
    # NaN counts as off track, as for back_on_track_time
    assert off_track_time([0.0, 1.0], [np.nan, 0.0], [0.0, 0.0]) == pytest.approx(1.0)


def test_time_off_track_of_a_sine_is_the_share_above_the_threshold():
    # |A sin(w t)| >= tol for a fraction 1 - (2/pi) asin(tol / A) of the time
    a, tol = 20.0, ON_TRACK_TOLERANCE
    t = np.linspace(0.0, 50.0, 500001)
    cross = a * np.sin(2 * np.pi * t / 5.0)
    share = 1.0 - 2.0 / np.pi * math.asin(tol / a)
    assert off_track_time(t, cross, np.zeros_like(t)) == pytest.approx(50.0 * share, rel=1e-3)
    # consistent with back on track: a run that ends on track was off before
    assert back_on_track_time(t, cross, np.zeros_like(t)) is not None


def test_control_travel_is_the_total_variation():
    # a sine of amplitude A over k periods travels 4 A k
    t = np.linspace(0.0, 3.0, 3001)
    el = 0.1 * np.sin(2 * np.pi * t)
    ail = np.where(t < 1.5, 0.0, 0.2)  # one step of 0.2 rad
    controls = {"elevator": el, "aileron": ail, "rudder": np.zeros_like(t),
                "throttle": 0.5 + 0.25 * np.sin(2 * np.pi * t)}
    c = control_travel(controls)
    assert c["surface_travel_rad"] == pytest.approx(4 * 0.1 * 3 + 0.2, rel=1e-4)
    assert c["throttle_travel"] == pytest.approx(4 * 0.25 * 3, rel=1e-4)
    assert control_travel({"elevator": el})["surface_travel_rad"] is None
