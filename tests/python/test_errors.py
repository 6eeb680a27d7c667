"""Bad input from Python raises an exception carrying the engine's message, never crashes."""

import numpy as np
import pytest

import alcal


@pytest.fixture(scope="module")
def pool(robot):
    return robot.sample(50, seed=5)


@pytest.mark.parametrize("bad, error, message", [
    (np.zeros((3, 6)), ValueError, r"q: expected shape \(N, 7\) or \(7,\), got \(3, 6\)"),
    (np.zeros((2, 3, 7)), ValueError, r"got \(2, 3, 7\)"),
    (np.zeros(6), ValueError, r"got \(6,\)"),
    (np.zeros((0, 7)), ValueError, "q: no rows"),
    (np.zeros((2, 7), dtype=complex), TypeError, "expected real numbers .* dtype complex128"),
    (np.array([["a"] * 7]), TypeError, "expected real numbers"),
    (np.array([[None] * 7]), TypeError, "dtype object"),
    (np.full((2, 7), np.nan), ValueError, r"q row 0 column 0: not a finite number"),
    (np.array([[0, 0, 0, np.inf, 0, 0, 0.0]]), ValueError, "row 0 column 3: not a finite number"),
    (np.full(7, 500.0), ValueError, r"q column 0 \(q0\): angle 500 deg outside the limits"),
    ("seven", TypeError, "expected real numbers"),
])
def test_bad_configurations_raise(robot, bad, error, message):
    with pytest.raises(error, match=message):
        robot.fk(bad)


def test_integer_configurations_are_converted_once(robot):
    q = np.array([[0, 20, 0, 30, 0, 0, 0], [-10, 40, 10, 50, 5, -5, 5]], dtype=np.int32)
    assert np.array_equal(robot.fk(q), robot.fk(q.astype(float)))


def test_selector_errors_carry_the_engines_message(robot, pool):
    with pytest.raises(ValueError, match="unknown method 'best'"):
        alcal.select("best", pool, 5)
    with pytest.raises(ValueError, match="batch size k = 51 is larger than the pool"):
        alcal.select("gsx", pool, 51)
    # The keyword, not the engine's field name.
    with pytest.raises(ValueError, match=r"^mcd needs a model \(model=\)$"):
        alcal.select("mcd", pool, 5)
    with pytest.raises(ValueError, match=r"^igs needs a model \(model=\)$"):
        alcal.query("igs", 2)
    with pytest.raises(ValueError, match="k: the batch size must be at least 1"):
        alcal.select("gsx", pool, 0)
    with pytest.raises(ValueError, match="order: unknown value 'zigzag'"):
        alcal.select("gsx", pool, 2, order="zigzag")
    with pytest.raises(ValueError, match="labels: 3 poses for a pool of 50"):
        alcal.select("igs", pool, 2, labels=np.zeros((3, 7)))
    with pytest.raises(ValueError, match="measured: expected a \\(q, poses\\) tuple"):
        alcal.select("gsx", pool, 2, measured=(pool,))
    with pytest.raises(ValueError, match="measured: q has 50 rows but poses has 2"):
        alcal.select("gsx", pool, 2, measured=(pool, np.zeros((2, 7))))
    with pytest.raises(ValueError, match="optimizer: unknown value 'simplex'"):
        alcal.query("gsx", 2, optimizer="simplex")
    with pytest.raises(ValueError, match="threads: must be in"):
        alcal.select("gsx", pool, 2, threads=0)
    with pytest.raises(ValueError, match="pool row 0 column 0 \\(q0\\): angle .* outside the limits"):
        alcal.select("gsx", pool + 1000, 2)


def test_file_errors_are_oserrors_naming_the_file(tmp_path):
    with pytest.raises(OSError, match="nothing.toml"):
        alcal.Robot.from_file(str(tmp_path / "nothing.toml"))
    (tmp_path / "bad.toml").write_text("name = 'x'\n[[link]]\na = 1.0\n")
    with pytest.raises((ValueError, OSError), match="bad.toml"):
        alcal.Robot.from_file(str(tmp_path / "bad.toml"))
    (tmp_path / "bad.alm").write_bytes(b"ALCALMLP but not a model")
    with pytest.raises(OSError, match="bad.alm"):
        alcal.Model.load(str(tmp_path / "bad.alm"))
    with pytest.raises(OSError, match="nothing.toml"):
        alcal.Scenario.from_file(str(tmp_path / "nothing.toml"))
    with pytest.raises(OSError, match="no_such_dir"):
        alcal.Robot.icub_right_arm().save(str(tmp_path / "no_such_dir" / "r.toml"))


def test_training_and_identification_check_their_inputs(robot):
    q = robot.sample(10, seed=1)
    poses = robot.fk(q)
    with pytest.raises(ValueError, match="q has 10 rows but poses has 9"):
        alcal.train(q, poses[:9], seed=1)
    with pytest.raises(ValueError, match="poses: expected shape \\(N, 7\\)"):
        alcal.train(q, poses[:, :6], seed=1)
    with pytest.raises(ValueError, match="unknown preset|preset"):
        alcal.train(q, poses, seed=1, preset="fastest")
    with pytest.raises(ValueError, match="lr: must be a positive number"):
        alcal.train(q, poses, seed=1, lr=-1.0)
    bad = poses.copy()
    bad[3, 4] = np.nan
    with pytest.raises(ValueError, match="poses row 3 column 4: not a finite number"):
        robot.identify(q, bad)
    with pytest.raises(ValueError, match="orientation_weight"):
        robot.identify(q, poses, orientation_weight=0)
    with pytest.raises(ValueError, match="n: must be at least 1"):
        robot.sample(0, seed=1)
    with pytest.raises(ValueError):
        robot.perturb(seed=1, sigma_a=-1)
    with pytest.raises(TypeError):
        robot.sample(5)  # the seed is required, as on the CLI


def test_calibrate_names_the_bad_setting():
    with pytest.raises(ValueError, match="unknown setting 'bach'"):
        alcal.calibrate(bach=5)
    with pytest.raises(TypeError, match="batch: expected an integer, got str"):
        alcal.calibrate(batch="many")
    with pytest.raises(ValueError, match="^batch"):
        alcal.calibrate(batch=0)
    with pytest.raises(ValueError, match="^reps"):
        alcal.calibrate(reps=0)
    with pytest.raises(ValueError, match="unknown method 'best'"):
        alcal.calibrate(method="best")
    with pytest.raises(ValueError, match="mode: unknown value 'swap'"):
        alcal.calibrate(mode="swap")
    with pytest.raises(ValueError, match="noise_pos: must be a non-negative number"):
        alcal.calibrate(noise_pos=-1.0)
    with pytest.raises(ValueError, match="scenario excludes robot"):
        alcal.calibrate(scenario="x.toml", robot="y.toml")
    with pytest.raises(TypeError, match="true_robot: expected a TrueRobot"):
        alcal.calibrate(true_robot=3)
