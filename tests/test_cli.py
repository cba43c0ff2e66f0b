"""The armswarm command end to end: summaries, JSON, exit codes."""

import json
import subprocess
import sys

import numpy as np
import pytest

from armswarm.cli import main


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "armswarm", *args], capture_output=True, text=True, timeout=120)


def test_plan_json_is_one_parsable_object_and_exit_0_on_success():
    out = run_cli("plan", "--robot", "planar5", "--scene", "paper-2", "--goal", "22", "22",
                  "--method", "pso-c", "--seed", "0", "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["success"] is True and data["status"] == "converged"
    assert {"success", "status", "message", "q", "error", "clearance", "iterations", "evaluations",
            "time_s"} <= data.keys()
    assert data["error"] <= 0.1


def test_readable_summary_by_default(capsys):
    assert main(["plan", "--scene", "paper-1", "--goal", "22", "22", "--seed", "1"]) == 0
    assert "SUCCESS [converged]" in capsys.readouterr().out


def test_an_honest_failure_exits_1(capsys):
    assert main(["plan", "--goal", "90", "0", "--seed", "0", "--max-iter", "20", "--json"]) == 1
    assert json.loads(capsys.readouterr().out)["status"] == "unreachable"


@pytest.mark.parametrize("args", [
    ["plan", "--goal", "1", "2", "--scene", "moon"],
    ["plan", "--goal", "1", "2", "--robot", "r2d2"],
    ["plan", "--goal", "1", "2", "--robot", "missing.urdf"],
])
def test_bad_input_exits_2_with_a_message(capsys, args):
    assert main(args) == 2
    assert "armswarm: error:" in capsys.readouterr().err


def test_argparse_errors_exit_2():
    out = run_cli("plan", "--method", "ga", "--goal", "1", "2")
    assert out.returncode == 2 and "invalid choice" in out.stderr
    out = run_cli("plan", "--swarm-tol", "coarse", "--goal", "1", "2")
    assert out.returncode == 2 and "expected auto, tol or a number > 0, got 'coarse'" in out.stderr
    out = run_cli("plan", "--goal", "1", "nan")
    assert out.returncode == 2 and "argument --goal: expected a finite number, got 'nan'" in out.stderr


def test_swarm_tol_tol_makes_the_swarm_meet_the_tolerance_alone(capsys):
    assert main(["plan", "--scene", "paper-2", "--goal", "22", "22", "--seed", "4", "--json", "--swarm-tol", "tol"]) == 0
    paper = json.loads(capsys.readouterr().out)
    assert main(["plan", "--scene", "paper-2", "--goal", "22", "22", "--seed", "4", "--json"]) == 0
    default = json.loads(capsys.readouterr().out)
    assert paper["swarm_success"] and paper["swarm_error"] <= 0.1
    assert default["success"] and default["evaluations"] < paper["evaluations"]


def test_plan_with_a_scene_file_and_a_urdf_path(tmp_path, capsys):
    import armswarm as aw

    path = aw.paper_scene(2).to_file(tmp_path / "two.toml")
    urdf = aw.robot_path("planar5")
    assert main(["plan", "--robot", str(urdf), "--scene", str(path), "--goal", "22", "22", "--seed", "2",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["scene"] == "paper-2"


def test_bench_paper_writes_tables_csv_json_and_a_plot(tmp_path, capsys):
    assert main(["bench", "paper", "--runs", "2", "--out", str(tmp_path), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "Table 5: two obstacles" in text and "0.2474" in text  # the paper's PSO-C time beside ours
    rows = (tmp_path / "paper_runs.csv").read_text().splitlines()
    assert len(rows) == 1 + 3 * 7 * 2  # header + scenes x (5 methods + de-best + scipy peer) x runs
    summary = json.loads((tmp_path / "paper_tables.json").read_text())["summary"]
    assert set(summary["2"]) == {"de", "pso-w", "pso-c", "qpso-w", "qpso-c", "de-best", "scipy-de"}
    assert (tmp_path / "paper_convergence.png").stat().st_size > 10_000


def test_bench_paper_speed_adds_the_plan_defaults_table(tmp_path, capsys):
    assert main(["bench", "paper", "--runs", "1", "--methods", "pso-c", "--speed", "--out", str(tmp_path),
                 "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "plan() with its defaults, two-obstacle scene" in text and "scipy DE to cost 5, then our polish" in text
    rows = (tmp_path / "speed_runs.csv").read_text().splitlines()
    assert len(rows) == 1 + 4  # header + defaults, pso-c, scipy-de, scipy-de+polish


def test_robots_lists_the_bundled_arm(capsys):
    assert main(["robots"]) == 0
    assert "planar5" in capsys.readouterr().out


def test_plan_html_writes_a_self_contained_animation(tmp_path, capsys):
    import re

    out = tmp_path / "plan.html"
    assert main(["plan", "--scene", "paper-2", "--goal", "22", "22", "--seed", "0", "--html", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["html"] == str(out)
    text = out.read_text()
    assert "<html" in text.lower() and not re.search(r"<(script|link)[^>]+(src|href)=[\"']https?://", text)
    assert out.stat().st_size < 2_000_000


def test_the_speed_benchmark_times_plan_defaults_against_both_scipy_peers(tmp_path):
    from armswarm.bench import paper

    rows = paper.speed(runs=2, methods=("pso-c", "qpso-w"), progress=False)
    assert [r.method for r in rows] == ["defaults", "pso-c", "qpso-w", "scipy-de", "scipy-de+polish"] * 2
    for r in rows:
        assert r.success and r.scene == 2
        if r.method not in ("scipy-de", "defaults"):  # the hand-over: the search stopped at reach / 10 = 5
            assert r.mode == "default" and r.error < 1e-6 and r.history[-1] <= 5.0
    defaults = [r for r in rows if r.method == "defaults"]
    assert all(r.iterations == 0 and r.error < 1e-6 for r in defaults)  # a local solve, no swarm
    # both scipy runs share one random stream: the hand-over run is the prefix of the full one
    full, handed = rows[3], rows[4]
    assert handed.history == full.history[:len(handed.history)] and len(handed.history) < len(full.history)
    summary = paper.speed_summary(rows)
    assert summary["scipy-de"]["speedup_vs_scipy"] == 1.0 and summary["pso-c"]["median_evals"] < 500
    assert "scipy DE to cost 5, then our polish" in paper.speed_markdown(rows)
    paths = paper.write_speed(rows, tmp_path)
    assert len(paths["csv"].read_text().splitlines()) == 1 + 10
    assert paths["png"].stat().st_size > 10_000


def test_bench_ik_runs_the_clutter_benchmark_and_writes_its_outputs(tmp_path, capsys):
    out = tmp_path / "bench"
    code = main(["bench", "ik", "--robot", "kinova", "--families", "shelf", "bin", "--targets", "2", "--variants",
                 "0", "--systems", "armswarm", "--mode", "pose", "--out", str(out), "--quiet"])
    assert code == 0
    text = capsys.readouterr().out
    assert "kinova, pose goals, 2 targets per family" in text and "| all | armswarm | 4 |" in text
    for name in ("ik_kinova_pose.csv", "ik_kinova_pose_summary.md", "ik_kinova_pose_summary.png"):
        assert (out / name).stat().st_size > 0


def test_plan_json_never_writes_infinity(tmp_path, capsys):
    from armswarm.urdf import planar_urdf

    urdf = tmp_path / "one.urdf"  # one link: no self-collision pair, and no obstacle: infinite clearance
    urdf.write_text(planar_urdf([10.0]))
    assert main(["plan", "--robot", str(urdf), "--goal", "0", "10", "--seed", "0", "--json"]) == 0

    def no_constant(name):
        raise AssertionError(f"{name} is not JSON")

    data = json.loads(capsys.readouterr().out, parse_constant=no_constant)
    assert data["success"] and data["clearance"] is None
    assert "no obstacle and no self-collision pair" in data["null_because"]["clearance"]
def test_plan_to_a_joint_goal_with_padding_writes_the_timed_trajectory(tmp_path):
    import armswarm as aw

    out = tmp_path / "traj.csv"
    goal = [0.4, -0.7, -1.4, -1.5, 0.9]
    assert aw.load_robot("planar5").clearance(np.array(goal), aw.paper_scene(2)) > 1.0  # free, beyond the padding
    r = run_cli("plan", "--robot", "planar5", "--scene", "paper-2", "--joint-goal", *map(str, goal),
                "--padding", "0.5", "--timing", "stop", "--velocity-scale", "0.5", "--seed", "0", "--json",
                "--trajectory-csv", str(out))
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["success"] and data["found_by"] == "given"
    assert data["q"] == goal
    traj = data["trajectory"]
    assert traj["joint_names"] == data["joint_names"] and traj["timing"] == "stop"
    assert traj["points"][-1]["positions"] == pytest.approx(data["q"])
    rows = out.read_text().splitlines()
    assert rows[0].split(",")[:2] == ["t", data["joint_names"][0]]
    assert len(rows) == len(traj["points"]) + 1
    speeds = np.abs(np.array([p["velocities"] for p in traj["points"]]))
    assert speeds.max() <= 0.5 * 1.0 + 1e-9  # planar5's URDF velocity 1 rad/s, scaled by 0.5


def test_plan_refuses_bad_path_options_in_one_line():
    for args, words in ((["--velocity-scale", "2"], "velocity_scale"), (["--path-planner", "ompl:Nope"], "RRTConnect"),
                        (["--padding", "-1"], "--padding")):
        r = run_cli("plan", "--robot", "planar5", "--goal", "22", "22", *args)
        assert r.returncode == 2 and words in r.stderr and "Traceback" not in r.stderr, (args, r.stderr)
    r = run_cli("plan", "--robot", "planar5", "--goal", "22", "22", "--trajectory-csv", "/nonexistent/dir/t.csv")
    assert r.returncode == 2 and "does not exist" in r.stderr
