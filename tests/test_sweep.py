"""Parameter sweeps: grids, seeds, identical rows on every backend (with a real Dask LocalCluster),
no run lost when a Dask worker dies, the CSV, plot and summary, and the `sweep` command."""

import csv
import json
import os
import signal
import threading
import time

import pytest

import armswarm as aw
from armswarm.cli import main
from armswarm.errors import InvalidInputError, UnknownChoiceError
from armswarm.executor import Executor, task_seed
from armswarm.sweep import TIMING_FIELDS, check_grid, parse_param, run_sweep, sweepable_params, valid_points

# A small, fast sweep on the paper's two-obstacle scene: 2 grid points x 6 runs.
GRID = {"c1": [2.0, 2.4], "c2": [3.2]}
RUNS = 6


def without_timings(rows):
    return [{k: v for k, v in r.record().items() if k not in TIMING_FIELDS} for r in rows]


@pytest.fixture(scope="module")
def scene():
    return aw.paper_scene(2)


@pytest.fixture(scope="module")
def reference(planar5, scene):
    """The sweep in this process (workers=1)."""
    return run_sweep(planar5, scene, "pso-c", GRID, runs=RUNS, seed=0, executor=Executor(workers=1))


@pytest.fixture(scope="module")
def dask_local():
    """A real distributed.LocalCluster: 2 single-threaded worker processes under nannies."""
    pytest.importorskip("distributed")
    with Executor(workers=2, scheduler="local", progress=False) as ex:
        yield ex


def test_parse_param_lists_and_inclusive_ranges():
    assert parse_param("c1=2.0,2.4,2.8") == ("c1", (2.0, 2.4, 2.8))
    assert parse_param(" mf = 0.1:1.0:0.3 ") == ("mf", (0.1, 0.4, 0.7, 1.0))
    assert parse_param("c2=3.2") == ("c2", (3.2,))
    for bad in ("c1", "c1=", "=2", "c1=2,x", "c1=nan", "c1=4:2:0.5", "c1=2:4:0", "c1=1:2"):
        with pytest.raises(InvalidInputError):
            parse_param(bad)


def test_grid_names_and_values_are_checked_against_the_methods_dataclass():
    assert list(sweepable_params("de")) == ["mf", "cf"]  # 'base' is a choice, not a number
    assert list(sweepable_params("pso-c")) == ["c1", "c2"]
    with pytest.raises(UnknownChoiceError, match="valid choices: c1, c2, w_start, w_end, w_iters") as info:
        check_grid("pso-w", {"c3": [1.0]})
    assert info.value.choices == ("c1", "c2", "w_start", "w_end", "w_iters")
    with pytest.raises(UnknownChoiceError, match="mf, cf"):
        check_grid("de", {"base": [1.0]})
    with pytest.raises(InvalidInputError, match="integer"):
        check_grid("pso-w", {"w_iters": [50.5]})
    assert check_grid("pso-w", {"w_iters": [50.0, 100]}) == {"w_iters": (50, 100)}
    with pytest.raises(InvalidInputError, match="more than once"):
        check_grid("pso-c", {"c1": [2.0, 2.0]})
    with pytest.raises(InvalidInputError, match="finite numbers"):
        check_grid("pso-c", {"c1": ["2"]})
    with pytest.raises(UnknownChoiceError, match="method"):
        check_grid("ga", {})


def test_points_a_method_refuses_fail_early_or_are_skipped():
    with pytest.raises(InvalidInputError, match=r"c1 \+ c2 > 4"):
        valid_points("pso-c", {"c1": [2.0, 2.4], "c2": [2.0]})
    points, skipped = valid_points("pso-c", {"c1": [2.0, 2.4], "c2": [2.0]}, skip_invalid=True)
    assert points == [(1, {"c1": 2.4, "c2": 2.0})]
    assert [(s.point, s.params) for s in skipped] == [(0, {"c1": 2.0, "c2": 2.0})]
    with pytest.raises(InvalidInputError, match="no valid grid point"):
        valid_points("pso-c", {"c1": [2.0], "c2": [2.0]}, skip_invalid=True)


def test_rows_cover_the_grid_times_runs_with_common_random_numbers(reference, planar5, scene):
    rows = reference.rows
    assert [(r.point, r.run) for r in rows] == [(p, k) for p in range(2) for k in range(RUNS)]
    assert [r.params for r in rows[::RUNS]] == [{"c1": 2.0, "c2": 3.2}, {"c1": 2.4, "c2": 3.2}]
    # run k has the same seed at every grid point, derived from (seed, k) only
    assert [r.seed for r in rows] == [task_seed(0, k) for k in range(RUNS)] * 2
    # any row can be replayed alone with plan()
    row = rows[RUNS + 3]
    p = aw.plan(planar5, (22, 22), scene, method="pso-c", seed=row.seed, path=False, params=row.params,
                swarm_tol="tol")
    assert (p.success, p.swarm_error, p.iterations, p.evaluations) == (row.success, row.swarm_error,
                                                                        row.iterations, row.evaluations)


def test_adding_grid_values_leaves_existing_rows_unchanged(planar5):
    small = run_sweep(planar5, aw.paper_scene(0), "pso-w", {"c1": [0.4]}, runs=2, seed=5)
    large = run_sweep(planar5, aw.paper_scene(0), "pso-w", {"c1": [0.4, 1.0]}, runs=2, seed=5)
    assert without_timings(small.rows) == without_timings(large.rows[:2])


def test_the_same_sweep_gives_identical_rows_in_process_on_local_processes_and_on_dask(
        reference, dask_local, planar5, scene):
    with Executor(workers=2, progress=False) as pool:
        on_pool = run_sweep(planar5, scene, "pso-c", GRID, runs=RUNS, seed=0, executor=pool)
    on_dask = run_sweep(planar5, scene, "pso-c", GRID, runs=RUNS, seed=0, executor=dask_local)
    assert dask_local.n_workers == 2
    assert without_timings(on_pool.rows) == without_timings(reference.rows)
    assert without_timings(on_dask.rows) == without_timings(reference.rows)
    # and through a scheduler address, as a remote cluster would be used
    with Executor(scheduler=dask_local.client.scheduler.address, progress=False) as remote:
        by_address = run_sweep(planar5, scene, "pso-c", GRID, runs=2, seed=0, executor=remote)
    assert without_timings(by_address.rows) == without_timings([r for r in reference.rows if r.run < 2])


def test_a_dask_worker_killed_mid_sweep_loses_no_run_and_no_row_is_doubled(dask_local, planar5, scene):
    client = dask_local.client
    kwargs = dict(runs=8, seed=1, max_iter=300)  # DE to the tolerance ("tol", the sweep default), mostly at its cap: ~50 ms per run, long enough to be caught
    with Executor(workers=2, progress=False) as pool:  # identical to in-process (test above), and faster
        expected = run_sweep(planar5, scene, "de", {"mf": [0.7]}, executor=pool, **kwargs)
    box = {}
    worker = threading.Thread(target=lambda: box.update(result=run_sweep(
        planar5, scene, "de", {"mf": [0.7]}, executor=dask_local, **kwargs)))
    worker.start()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:  # wait until a worker is running one of our tasks ...
        busy = {w: keys for w, keys in client.processing().items() if any("run_sweep_task" in k for k in keys)}
        if busy:
            break
        time.sleep(0.01)
    victim, keys = next(iter(busy.items()))
    pids = client.run(os.getpid)
    os.kill(pids[victim], signal.SIGKILL)  # ... and kill it: its nanny starts a new one
    worker.join(timeout=120)
    assert not worker.is_alive()
    result = box["result"]
    assert [(r.point, r.run) for r in result.rows] == [(0, k) for k in range(8)]  # every run exactly once
    assert without_timings(result.rows) == without_timings(expected.rows)      # and the same rows
    # the scheduler saw the killed worker's tasks go back from processing and finish elsewhere
    log = client.run_on_scheduler(lambda dask_scheduler: [(e[0], e[1], e[2]) for e in dask_scheduler.transition_log
                                                          if e[0] in keys])
    assert any(start == "processing" and end == "released" for _, start, end in log)
    assert any(start == "processing" and end == "memory" for _, start, end in log)
    assert pids[victim] not in client.run(os.getpid).values()


def test_summary_csv_and_heatmap(reference, tmp_path):
    summary = reference.summary()
    assert [s.runs for s in summary] == [RUNS, RUNS]
    assert all(0 <= s.success_rate <= 1 and s.median_iterations >= 1 for s in summary)
    table = reference.table()
    assert "| point | c1 | c2 | runs | success |" in table and len(table.splitlines()) == 4
    path = reference.write_csv(tmp_path / "s.csv")
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == reference.columns == ["method", "point", "c1", "c2", "run", "seed", "success",
                                                  "swarm_success", "status", "swarm_error", "error", "iterations",
                                                  "evaluations", "swarm_time_s", "time_s"]
    assert len(rows) == 2 * RUNS
    assert float(rows[0]["swarm_error"]) == reference.rows[0].swarm_error  # floats round-trip exactly
    png = reference.plot(tmp_path / "s.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_sweep_command_writes_csv_png_and_prints_a_summary(tmp_path, capsys):
    out = tmp_path / "sweep.csv"
    code = main(["sweep", "--scene", "paper-0", "--method", "pso-w", "--param", "c1=0.4,0.8", "--param", "c2=0.6",
                 "--runs", "2", "--seed", "0", "--out", str(out), "--workers", "1", "--quiet"])
    assert code == 0
    text = capsys.readouterr().out
    assert "2 grid points x 2 runs = 4 runs on this process" in text and "| 0 | 0.4 | 0.6 | 2 |" in text
    assert len(out.read_text().splitlines()) == 1 + 4
    assert (tmp_path / "sweep.png").stat().st_size > 10_000  # one swept parameter: bar plot


def test_sweep_command_json_and_bad_input(tmp_path, capsys):
    code = main(["sweep", "--method", "pso-c", "--param", "c1=2.4", "--runs", "1", "--out", str(tmp_path / "a.csv"),
                 "--no-plot", "--workers", "1", "--json"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert data["grid"] == {"c1": [2.4]} and data["summary"][0]["runs"] == 1 and data["png"] is None
    assert not (tmp_path / "a.png").exists()
    for args, message in ((["--param", "c9=1"], "valid choices: c1, c2"),
                          (["--param", "c1=2", "--param", "c2=2"], "c1 + c2 > 4"),
                          (["--param", "c1=2", "--param", "c1=3"], "given twice"),
                          (["--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "1"], "cannot reach")):
        assert main(["sweep", "--method", "pso-c", "--out", str(tmp_path / "b.csv"), *args]) == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "b.csv").exists()
