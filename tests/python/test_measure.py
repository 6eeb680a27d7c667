"""alcal.identify, alcal.eval and alcal.Cell against the CLI on a simulated tracker log."""

import numpy as np
import pytest

import alcal

CELL = """[sensor]
xyz_mm = [2500.0, -1200.0, 900.0]
quat_wxyz = [0.6, 0.2, -0.3, 0.714142842854285]
[[target]]
id = 0
offset_mm = [40.0, 10.0, 30.0]
[[target]]
id = 1
offset_mm = [-20.0, 35.0, 15.0]
"""


@pytest.fixture()
def tracker_log(cli, tmp_path):
    cli("perturb", "--seed", 4, "--sigma-a", 1, "--sigma-d", 1, "--sigma-alpha", 0.3, "--sigma-offset", 0.3,
        "--out", tmp_path / "true.toml")
    (tmp_path / "true_cell.toml").write_text(CELL)
    for name, seed in (("train", 1), ("test", 2)):
        cli("sample", "--n", 60, "--seed", seed, "--label", "--true-robot", tmp_path / "true.toml",
            "--noise-pos", 0.02, "--cell", tmp_path / "true_cell.toml", "--out", tmp_path / f"{name}.csv")
    return tmp_path


def read_log(path):
    """The measurement CSV as the dict of arrays alcal.identify also takes."""
    data = np.genfromtxt(path, delimiter=",", names=True)
    q = np.column_stack([data[f"q{j}"] for j in range(7)])
    return {"q": q, "xyz": np.column_stack([data["x"], data["y"], data["z"]]),
            "target": data["target"], "config": data["config"], "sigma_mm": data["sigma_mm"]}


def test_identify_and_eval_give_what_the_cli_writes(cli, tracker_log):
    d = tracker_log
    cli("identify", "--measurements", d / "train.csv", "--out", d / "id.toml", "--cell-out", d / "cell.toml")
    cli("eval", "--robot", d / "id.toml", "--cell", d / "cell.toml", "--measurements", d / "test.csv",
        "--out", d / "errors.csv")
    r = alcal.identify(alcal.Robot.icub_right_arm(), str(d / "train.csv"))
    assert r.robot.to_toml() == (d / "id.toml").read_text()
    assert r.cell_toml == (d / "cell.toml").read_text()
    assert r.report_json == (d / "id.observability.json").read_text()
    assert r.rank == r.estimated
    # The robot as the CLI's eval reads it back (degrees in the file: the last bit may move).
    e = alcal.eval(alcal.Robot.from_file(str(d / "id.toml")), str(d / "test.csv"),
                   alcal.Cell.from_file(str(d / "cell.toml")))
    lines = (d / "errors.csv").read_text().splitlines()
    assert lines[0] == "target,n,mean_mm,rms_mm,p95_mm,max_mm,mean_deg,p95_deg,max_deg"
    cli_all = lines[-1].split(",")
    assert e["target"][-1] == -1 and int(cli_all[1]) == e["n"][-1] == 120
    assert float(cli_all[2]) == e["mean_mm"][-1]
    assert np.isnan(e["mean_deg"][-1])
    assert e["mean_mm"][-1] < 0.05


def test_identify_with_joint_errors_gives_what_the_cli_writes(cli, tracker_log):
    d = tracker_log
    cli("identify", "--measurements", d / "train.csv", "--harmonics", 1, "--out", d / "je.toml",
        "--cell-out", d / "je_cell.toml")
    r = alcal.identify(alcal.Robot.icub_right_arm(), str(d / "train.csv"), harmonics=1)
    assert "[joint_errors]" in r.robot.to_toml()
    assert r.robot.to_toml() == (d / "je.toml").read_text()
    assert r.cell_toml == (d / "je_cell.toml").read_text()
    with pytest.raises(ValueError, match="compliance form 'stiff'"):
        alcal.identify(alcal.Robot.icub_right_arm(), str(d / "train.csv"), compliance="stiff")


def test_arrays_give_the_same_result_as_the_file(tracker_log):
    d = tracker_log
    robot = alcal.Robot.icub_right_arm()
    from_file = alcal.identify(robot, str(d / "train.csv"))
    from_arrays = alcal.identify(robot, read_log(d / "train.csv"))
    assert from_arrays.robot.to_toml() == from_file.robot.to_toml()
    cell = from_arrays.cell
    assert [t["id"] for t in cell.targets] == [0, 1]
    assert cell.stations[0]["identification"] == "identified"
    assert alcal.Cell.from_toml(cell.to_toml()).to_toml() == cell.to_toml()


def test_bad_measurements_name_the_key_or_row(tracker_log):
    robot = alcal.Robot.icub_right_arm()
    log = read_log(tracker_log / "train.csv")
    with pytest.raises(ValueError, match="unknown key 'xy'"):
        alcal.identify(robot, {**log, "xy": log["xyz"]})
    bad = dict(log)
    bad["target"] = log["target"] + 0.5
    with pytest.raises(ValueError, match=r"measurements\['target'\] row 0: must be a whole number"):
        alcal.identify(robot, bad)
    nan = dict(log)
    nan["xyz"] = log["xyz"].copy()
    nan["xyz"][3, 1] = np.nan
    with pytest.raises(ValueError, match=r"measurements\['xyz'\] row 3"):
        alcal.identify(robot, nan)
    with pytest.raises(ValueError, match="field 'state'"):
        alcal.Cell.from_toml("[sensor]\nstate = 'maybe'\n")
    with pytest.raises(ValueError, match="loss"):
        alcal.identify(robot, log, loss="square")


def test_report_gives_what_the_cli_writes(cli, tracker_log, monkeypatch):
    d = tracker_log
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "0")
    cli("identify", "--measurements", d / "train.csv", "--out", d / "id.toml", "--cell-out", d / "cell.toml")
    args = dict(measurements=str(d / "test.csv"), cell=str(d / "cell.toml"), model=str(d / "id.toml"),
                observability=str(d / "id.observability.json"))
    cli("report", *[x for k, v in args.items() for x in (f"--{k}", v)], "--out", d / "cli.html")
    text = alcal.report(str(d / "py.html"), **args)
    import json
    a, b = json.loads((d / "cli.json").read_text()), json.loads(text)
    assert a["errors"] == b["errors"] and a["summary"] == b["summary"]
    assert a["provenance"]["date"] == b["provenance"]["date"] == "1970-01-01 00:00 UTC"
    assert (d / "py.json").read_text() == text


def read_results(path):
    return np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")


def test_calibrate_replay_gives_what_the_cli_writes(cli, tracker_log):
    d = tracker_log
    cli("calibrate", "--replay", d / "train.csv", "--method", "maxdet", "--pose-counts", "10,20",
        "--reps", 2, "--seed", 3, "--out", d / "replay.csv")
    want = read_results(d / "replay.csv")
    got = alcal.calibrate(replay=str(d / "train.csv"), method="maxdet", pose_counts=[10, 20], reps=2,
                          seed=3, as_frame=False)
    assert list(got["model"]) == ["dh"] * 4
    assert list(got["poses"]) == list(want["poses"])
    assert list(got["rows"]) == list(want["rows"])
    np.testing.assert_array_equal(got["mean_mm"], want["mean_mm"])
    np.testing.assert_array_equal(got["max_mm"], want["max_mm"])
    with pytest.raises(ValueError, match="method = mcd; model kind dh has no network"):
        alcal.calibrate(replay=str(d / "train.csv"), method="mcd", pose_counts=[10])
    with pytest.raises(ValueError, match="test_fraction is a setting of replay"):
        alcal.calibrate(test_fraction=0.3)


def test_calibrate_through_a_scenario_cell_gives_what_the_cli_writes(cli, tmp_path, data_dir):
    scenario = str(data_dir / "scenarios" / "ur5e_tracker.toml")
    cli("calibrate", "--scenario", scenario, "--method", "auto", "--pose-counts", "20,40",
        "--pool-size", 1000, "--seed", 2, "--out", tmp_path / "cell.csv")
    want = read_results(tmp_path / "cell.csv")
    got = alcal.calibrate(scenario=scenario, method="auto", pose_counts=[20, 40], pool_size=1000,
                          seed=2, as_frame=False)
    np.testing.assert_array_equal(got["mean_mm"], want["mean_mm"])
    assert list(got["regime"]) == list(want["regime"])
