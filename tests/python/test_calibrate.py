"""alcal.calibrate runs the engine's loop: its records are the CLI's results file, byte for byte."""

import sys
import threading

import numpy as np
import pytest

import alcal
from conftest import g17

# Small enough for the sanitizer build: a few poses, a few training steps.
QUICK = dict(batch=8, iterations=2, pool_size=200, pretrain_samples=100, pretrain_epochs=1, train_epochs=1, seed=3)
CLI_QUICK = ["--batch", 8, "--iterations", 2, "--pool-size", 200, "--pretrain-samples", 100, "--pretrain-epochs", 1,
             "--train-epochs", 1, "--seed", 3]


def results_text(r):
    """The CLI's results file from the returned columns (alcal/io/results_file: %.17g numbers)."""
    lines = ["method,mode,batch,pool,rep,iteration,n_train,position_mm,angular_rad,geodesic_deg,travel_deg,"
             "validation_mm,uncertainty,stopped_by,scenario,model"]
    for i in range(len(r["rep"])):
        lines.append(",".join([
            str(r["method"][i]), str(r["mode"][i]), str(r["batch"][i]), str(r["pool"][i]), str(r["rep"][i]),
            str(r["iteration"][i]), str(r["n_train"][i]),
            *(g17(r[c][i]) for c in ("position_mm", "angular_rad", "geodesic_deg", "travel_deg", "validation_mm",
                                     "uncertainty")),
            str(r["stopped_by"][i]), str(r["scenario"][i]), str(r["model"][i])]))
    return "\n".join(lines) + "\n"


def test_a_scenario_calibration_gives_the_cli_results_file(cli, data_dir, tmp_path):
    scenario = data_dir / "scenarios" / "geometric.toml"
    cli("calibrate", "--scenario", scenario, "--method", "gsx", *CLI_QUICK, "--out", tmp_path / "r.csv")
    stages = set()
    r = alcal.calibrate(dict(scenario=str(scenario), method="gsx", **QUICK), as_frame=False,
                        progress=lambda p: stages.add(p["stage"]))
    assert results_text(r) == (tmp_path / "r.csv").read_text()
    assert {"pretrain", "select", "label", "train", "eval"} <= stages
    assert r["n_train"].tolist() == [0, 8, 16] and r["position_mm"].dtype == np.float64
    assert (r["train_s"] >= 0).all() and r["scenario"][0] == "geometric"
    # A Scenario object, keyword settings and two threads: the same records.
    again = alcal.calibrate(scenario=alcal.Scenario.from_file(str(scenario)), method="gsx", threads=2, as_frame=False,
                            **QUICK)
    assert results_text(again) == results_text(r)


def test_query_mode_dh_calibration_with_a_stop_rule_gives_the_cli_results_file(cli, robot, tmp_path):
    robot.perturb(seed=2, sigma_a=0.5, sigma_offset=0.2).save(str(tmp_path / "true.toml"))
    # The file's robot: its angles went through degrees, so they may differ from perturb's in the last bit.
    true = alcal.Robot.from_file(str(tmp_path / "true.toml"))
    cli("calibrate", "--true-robot", tmp_path / "true.toml", "--model-kind", "dh", "--mode", "query", "--method",
        "random", "--pose-counts", "10,20,30", "--max-poses", 20, "--noise-pos", 0.1, *CLI_QUICK[2:],
        "--out", tmp_path / "r.csv")
    r = alcal.calibrate(dict(true_robot=true, model_kind="dh", mode="query", method="random", pose_counts=[10, 20, 30],
                             max_poses=20, noise_pos=0.1, **{k: v for k, v in QUICK.items() if k != "batch"}),
                        as_frame=False)
    assert results_text(r) == (tmp_path / "r.csv").read_text()
    assert r["stopped_by"][-1] == "budget"


class Stop(Exception):
    pass


def test_an_exception_in_the_progress_callback_stops_the_run():
    def progress(p):
        if p["stage"] == "select":
            raise Stop("enough")

    with pytest.raises(Stop, match="enough"):
        alcal.calibrate(method="random", progress=progress, **QUICK)


def test_long_calls_release_the_gil(robot):
    # While the engine computes, another Python thread keeps running.
    q = robot.sample(200000, seed=1)
    done = threading.Event()
    result = {}

    def work():
        result["fk"] = robot.fk(q)
        result["r"] = alcal.calibrate(method="gsx", as_frame=False, **QUICK)
        done.set()

    t = threading.Thread(target=work)
    ticks = 0
    t.start()
    while not done.is_set():
        ticks += 1
        done.wait(0.001)
    t.join()
    assert ticks >= 5
    assert np.array_equal(result["fk"][::1000], robot.fk(q[::1000]))
    assert len(result["r"]["rep"]) == 3


def test_the_records_are_a_dataframe_with_pandas_and_a_dict_of_arrays_without(monkeypatch):
    import pandas  # tools/install-deps installs python3-pandas

    frame = alcal.calibrate(method="random", **QUICK)
    columns = alcal.calibrate(method="random", as_frame=False, **QUICK)
    assert isinstance(frame, pandas.DataFrame) and isinstance(columns, dict)
    assert list(frame.columns) == list(columns) and len(frame) == 3
    for name, values in columns.items():
        assert isinstance(values, np.ndarray), name
        if not name.endswith("_s"):  # the timings differ from run to run
            np.testing.assert_array_equal(frame[name].to_numpy(), values, err_msg=name)  # NaN == NaN here
    assert frame["n_train"].dtype == np.int64 and frame["position_mm"].dtype == np.float64
    assert frame["method"].tolist() == ["random"] * 3 and results_text(frame) == results_text(columns)
    # Without pandas (an import of it fails): the dict by default, ImportError when a frame is asked for.
    monkeypatch.setitem(sys.modules, "pandas", None)
    without = alcal.calibrate(method="random", **QUICK)
    assert isinstance(without, dict) and results_text(without) == results_text(columns)
    with pytest.raises(ImportError):
        alcal.calibrate(method="random", as_frame=True, **QUICK)
