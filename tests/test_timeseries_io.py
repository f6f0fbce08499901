"""Parquet time series: round trip of values, units in the schema and run metadata."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest

from morphnav.navigation import Obstacle
from morphnav.results.synthetic import straight_path, synthetic_record
from morphnav.results.timeseries import METADATA_KEY, read_timeseries, write_timeseries
from morphnav.simulation.record import COLUMNS, Event


@pytest.fixture
def record():
    t = np.arange(0.0, 10.0, 0.5)
    fallback = np.array([""] * t.size, dtype=object)
    fallback[[3, 4]] = "shifted"
    fallback[7] = "safe"
    return synthetic_record(
        [straight_path((0, 0, 100), (30, 0, 0)), straight_path((0, 50, 120), (30, 0, 1))], t,
        obstacles=[Obstacle.sphere((150, 10, 100), 20.0)], names=["A", "B"],
        overrides=[{"fallback": fallback, "nmpc_time": np.linspace(0.001, 0.01, t.size)}],
        scenario="crossing", seed=1234, status="collision",
        event=Event("collision", 9.5, 1, "A and B 0.4 m apart", other=0, clearance=-9.6))


def test_round_trip_values_and_units(record, tmp_path):
    path = write_timeseries(record, tmp_path / "sub" / "timeseries.parquet")
    assert path.is_file()
    cols, units, meta = read_timeseries(path)
    assert list(cols)[: len(COLUMNS)] == list(COLUMNS)
    for k, v in record.columns.items():
        got = cols[k]
        if np.asarray(v).dtype.kind in "OUS":
            assert list(got) == [str(x) for x in v], k
        else:
            np.testing.assert_array_equal(got, v, err_msg=k)
    assert units == {k: COLUMNS[k] for k in cols}
    assert units["north"] == "m" and units["nmpc_time"] == "s" and units["phi"] == "rad"
    assert cols["aircraft"].dtype.kind == "i"
    assert list(cols["fallback"][3:5]) == ["shifted", "shifted"]
    assert meta["scenario"] == "crossing"
    assert meta["seed"] == 1234
    assert meta["status"] == "collision"
    assert meta["aircraft_names"] == ["A", "B"]
    # the whole event, the other aircraft and the clearance included (as metrics.json)
    assert meta["event"] == {"kind": "collision", "time_s": 9.5, "aircraft": 1, "other": 0,
                             "clearance_m": -9.6, "detail": "A and B 0.4 m apart"}


def test_units_are_field_metadata_readable_by_plain_pyarrow(record, tmp_path):
    path = write_timeseries(record, tmp_path / "ts.parquet")
    schema = pq.read_schema(path)
    assert schema.field("mp_v_height").metadata == {b"unit": b"m/s"}
    assert schema.field("throttle").metadata == {b"unit": b"1"}
    meta = json.loads(schema.metadata[METADATA_KEY.encode()])
    assert {"scenario", "seed", "status"} <= set(meta)


def test_non_finite_and_extra_columns(tmp_path):
    t = np.arange(3.0)
    rec = synthetic_record([straight_path((0, 0, 0), (1, 0, 0))], t,
                           overrides=[{"my_extra": np.array([1.0, np.nan, 3.0])}])
    assert np.all(np.isinf(rec.columns["min_clearance"]))  # no obstacles
    cols, units, meta = read_timeseries(write_timeseries(rec, tmp_path / "ts.parquet"))
    assert np.all(np.isinf(cols["min_clearance"]))
    assert np.isnan(cols["my_extra"][1]) and units["my_extra"] == ""
    assert meta["event"] is None


def test_unequal_lengths_rejected(record, tmp_path):
    record.columns["t"] = record.columns["t"][:-1]
    with pytest.raises(ValueError, match="same length"):
        write_timeseries(record, tmp_path / "bad.parquet")
