"""Campaign faults: a lost worker and an unreadable run file are runs without a result:
never counted as events, named, and flown again by a resume."""

import json
from pathlib import Path

import pytest

from input_files import campaign_past_sphere
from morphnav.campaign import cli_report, cli_run
from morphnav.campaign.runner import _failed
from morphnav.campaign.store import RunStore

# 4 short runs (3 s simulated, about 155 m flown) of one aircraft towards the run-C
# sphere moved to 1000-1100 ft (300-340 m) ahead: it is never reached.
CAMPAIGN = campaign_past_sphere("ci-faults", runs=4, seed=11, worst=2, duration="3 s",
                                sphere_north=("-1500 ft", "-1400 ft"))


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    d = tmp_path_factory.mktemp("faults")
    path = d / "ci-faults.toml"
    path.write_text(CAMPAIGN)
    out = d / "out"
    summary = cli_run(path, out, workers=1, progress=False)
    return path, out, summary


def _summary(out):
    data = json.loads((Path(out) / "summary.json").read_text())
    return json.dumps(data, sort_keys=True).replace(str(out), "DIR")


def _lose(store, run):
    """Rewrite a run's file as the runner records a run whose workers died repeatedly."""
    row = store.read().to_pylist()[run]
    row.update(_failed("worker_lost", "KilledWorker: attempted to run task 3 times"))
    row["worker"] = ""
    store.write(row)


def test_given_a_lost_worker_then_it_is_no_event_and_a_resume_flies_it(flown, tmp_path):
    path, out, first = flown
    assert first["finished"] == 4 and first["events"]["any"]["count"] == 0
    work = tmp_path / "out"
    cli_run(path, work, workers=1, progress=False)  # the same campaign, to damage
    store = RunStore(work)
    _lose(store, 2)
    assert store.read().to_pylist()[2]["status"] == "worker_lost"
    # when the report is written over the lost run
    summary = cli_report(work, echo=False)
    # then the lost run has no result: missing and named, not an error or any event
    assert summary["lost_workers"] == [2]
    assert summary["finished"] == 3 and summary["missing"] == 1
    assert summary["events"]["any"]["count"] == 0
    assert summary["events"]["error"]["count"] == 0
    assert summary["events"]["any"]["runs"] == 3
    assert "worker_lost" not in summary["status_counts"]
    # when the campaign runs again, then it flies that run and the summary is whole again
    again = cli_run(path, work, workers=1, progress=False)
    assert again["run"]["flown"] == 1 and again["run"]["skipped"] == 3
    assert again["lost_workers"] == [] and again["finished"] == 4
    assert _summary(work) == _summary(out)


def test_given_a_corrupt_run_file_then_it_is_named_and_a_resume_flies_it(flown, tmp_path,
                                                                       capsys):
    path, out, _ = flown
    work = tmp_path / "out"
    cli_run(path, work, workers=1, progress=False)
    bad = RunStore(work).path(1, "m")
    bad.write_bytes(bad.read_bytes()[:40])  # a truncated file (a disk fault, a bad copy)
    capsys.readouterr()
    # when the report is written, then it names the file instead of a pyarrow traceback
    summary = cli_report(work)
    assert summary["corrupt_run_files"] == [bad.name]
    assert summary["finished"] == 3
    assert bad.name in capsys.readouterr().err
    # when the campaign runs again, then it names the file and flies the run again
    again = cli_run(path, work, workers=1, progress=False)
    err = capsys.readouterr().err
    assert str(bad) in err and "flies it again" in err
    assert again["run"]["flown"] == 1 and again["run"]["corrupt"]
    assert again["corrupt_run_files"] == [] and again["finished"] == 4
    assert _summary(work) == _summary(out)


def test_given_a_worker_killed_mid_campaign_then_no_run_is_lost_or_counted_twice(flown,
                                                                                 tmp_path):
    # given the same campaign on a local cluster of 2 worker processes
    import os
    import signal
    import threading
    import time

    from dask.distributed import Client

    from morphnav.campaign.runner import local_cluster

    path, out, _ = flown
    work = tmp_path / "out"
    cluster = local_cluster(2)
    result, killed = [], []
    try:
        with Client(cluster) as c:
            pids = list(c.run(os.getpid).values())
        th = threading.Thread(target=lambda: result.append(cli_run(
            path, work, scheduler=cluster.scheduler_address, progress=False)))
        th.start()
        # when a worker process is killed (SIGKILL) once the first run is written
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and th.is_alive():
            done = list((work / "runs").glob("*.parquet")) if (work / "runs").is_dir() else []
            if done:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(len(done))
                break
            time.sleep(0.05)
        th.join(600)
    finally:
        cluster.close()
    assert killed and killed[0] < 4, "the kill came after the campaign"
    # then Dask flies its run again elsewhere: every run once, none lost, the same summary
    summary = result[0]
    assert summary["finished"] == 4 and summary["lost_workers"] == []
    assert len(list((work / "runs").glob("*.parquet"))) == 4
    assert _summary(work) == _summary(out)
