"""Robots, true robots and scenarios from Python give the CLI's bytes on the same inputs."""

import tomllib

import numpy as np
import pytest

import alcal
from conftest import csv_text, dataset_text, read_csv, write_configs, write_labeled


def test_the_embedded_arm_is_the_robot_file_and_its_limits_are_the_files(robot, data_dir):
    path = data_dir / "icub_right_arm.toml"
    from_file = alcal.Robot.from_file(str(path))
    assert from_file.to_toml() == robot.to_toml()
    # An independent reading of the same file: Python's own TOML parser.
    links = tomllib.loads(path.read_text())["link"]
    joints = [l for l in links if "min" in l]
    assert robot.dof == len(joints) == 7
    assert robot.num_links == len(links)
    np.testing.assert_allclose(robot.lower, [l["min"] for l in joints], rtol=0, atol=1e-12)
    np.testing.assert_allclose(robot.upper, [l["max"] for l in joints], rtol=0, atol=1e-12)
    assert [l["fixed"] for l in robot.links] == ["fixed" in l for l in links]
    assert robot.base.shape == (4, 4)
    assert alcal.Robot.from_toml(robot.to_toml()).to_toml() == robot.to_toml()


def test_sample_gives_the_cli_rows(cli, robot, tmp_path):
    cli("sample", "--n", 64, "--seed", 9, "--out", tmp_path / "s.csv")
    q = robot.sample(64, seed=9)
    assert q.shape == (64, 7) and q.dtype == np.float64
    assert csv_text([f"q{j}" for j in range(7)], q) == (tmp_path / "s.csv").read_text()


def test_fk_gives_the_cli_file_byte_for_byte(cli, robot, tmp_path):
    q = robot.sample(300, seed=3)
    write_configs(tmp_path / "q.csv", q)
    cli("fk", "--in", tmp_path / "q.csv", "--out", tmp_path / "fk.csv")
    poses = robot.fk(q)
    assert poses.shape == (300, 7)
    assert dataset_text(q, poses) == (tmp_path / "fk.csv").read_text()
    # One configuration, more threads, other layouts and dtypes: the same numbers.
    assert robot.fk(q[5]).shape == (7,)
    assert np.array_equal(robot.fk(q[5]), poses[5])
    assert np.array_equal(robot.fk(q, threads=2), poses)
    assert np.array_equal(robot.fk(np.asfortranarray(q)), poses)
    assert np.array_equal(robot.fk(np.ascontiguousarray(q[::-1])[::-1]), poses)  # negative strides
    assert np.array_equal(robot.fk(q.tolist()), poses)
    assert np.array_equal(robot.fk(q.astype(">f8")), poses)  # another byte order
    q32 = q.astype(np.float32)
    assert np.array_equal(robot.fk(q32), robot.fk(q32.astype(np.float64)))


def test_fk_hands_its_result_to_numpy_without_a_copy(robot):
    poses = robot.fk(robot.sample(10, seed=1))
    assert poses.flags.c_contiguous and not poses.flags.owndata and poses.base is not None


def test_fk_clamps_on_request_as_the_cli_does(cli, robot, tmp_path):
    q = robot.sample(4, seed=2)
    q[1, 0] = robot.upper[0] + 5
    q[2, 3] = robot.lower[3] - 1
    write_configs(tmp_path / "q.csv", q)
    cli("fk", "--clamp", "--in", tmp_path / "q.csv", "--out", tmp_path / "fk.csv")
    _, expected = read_csv(tmp_path / "fk.csv")
    assert np.array_equal(robot.fk(q, clamp=True), expected[:, 7:])
    with pytest.raises(ValueError, match=r"q row 1 column 0 \(q0\): angle .* outside the limits"):
        robot.fk(q)


def test_perturb_writes_the_cli_robot(cli, robot, tmp_path):
    cli("perturb", "--seed", 4, "--sigma-a", 0.5, "--sigma-d", 0.4, "--sigma-alpha", 0.2, "--sigma-offset", 0.3,
        "--out", tmp_path / "true.toml")
    true = robot.perturb(seed=4, sigma_a=0.5, sigma_d=0.4, sigma_alpha=0.2, sigma_offset=0.3)
    assert true.to_toml() == (tmp_path / "true.toml").read_text()
    assert alcal.Robot.from_file(str(tmp_path / "true.toml")).to_toml() == true.to_toml()
    true.save(str(tmp_path / "saved.toml"))
    assert (tmp_path / "saved.toml").read_text() == true.to_toml()


def test_sample_labels_as_cli_sample_label_with_noise(cli, robot, tmp_path):
    robot.perturb(seed=4, sigma_a=0.5, sigma_offset=0.2).save(str(tmp_path / "true.toml"))
    true = alcal.Robot.from_file(str(tmp_path / "true.toml"))  # the CLI's robot, angles through degrees
    cli("sample", "--n", 40, "--seed", 11, "--label", "--true-robot", tmp_path / "true.toml", "--noise-pos", 0.3,
        "--noise-rot", 0.05, "--out", tmp_path / "l.csv")
    q, poses = alcal.TrueRobot(true).sample(40, seed=11, noise_pos=0.3, noise_rot=0.05)
    assert np.array_equal(q, robot.sample(40, seed=11))
    assert csv_text([f"q{j}" for j in range(7)] + ["x", "y", "z", "qw", "qx", "qy", "qz"],
                    np.hstack([q, poses])) == (tmp_path / "l.csv").read_text()


def test_measure_labels_as_cli_sample_in_label(cli, robot, data_dir, tmp_path):
    robot.perturb(seed=5, sigma_d=0.5, sigma_alpha=0.1).save(str(tmp_path / "true.toml"))
    true = alcal.TrueRobot(alcal.Robot.from_file(str(tmp_path / "true.toml")))
    q = robot.sample(25, seed=8)
    write_configs(tmp_path / "q.csv", q)
    cli("sample", "--in", tmp_path / "q.csv", "--seed", 3, "--label", "--true-robot", tmp_path / "true.toml",
        "--noise-pos", 0.2, "--noise-rot", 0.1, "--out", tmp_path / "l.csv")
    assert dataset_text(q, true.measure(q, seed=3, noise_pos=0.2, noise_rot=0.1)) == (tmp_path / "l.csv").read_text()
    scenario = alcal.Scenario.from_file(str(data_dir / "scenarios" / "compliant.toml"))
    cli("sample", "--in", tmp_path / "q.csv", "--seed", 4, "--label", "--scenario",
        data_dir / "scenarios" / "compliant.toml", "--out", tmp_path / "s.csv")
    assert dataset_text(q, scenario.measure(q, seed=4)) == (tmp_path / "s.csv").read_text()


def test_measure_adds_the_noise_it_is_asked_for(robot):
    true = alcal.TrueRobot(robot.perturb(seed=4, sigma_a=0.5))
    q = robot.sample(4000, seed=3)
    exact = true.robot.fk(q)
    assert np.array_equal(true.poses(q), exact) and np.array_equal(true.measure(q), exact)
    noisy = true.measure(q, seed=2, noise_pos=0.5)
    assert np.std(noisy[:, :3] - exact[:, :3]) == pytest.approx(0.5, rel=0.05)
    assert np.array_equal(noisy, true.measure(q, seed=2, noise_pos=0.5))
    assert not np.array_equal(noisy, true.measure(q, seed=3, noise_pos=0.5))


def test_scenario_sample_labels_as_cli_sample_scenario(cli, data_dir, tmp_path):
    path = data_dir / "scenarios" / "backlash.toml"
    cli("sample", "--n", 30, "--seed", 5, "--label", "--scenario", path, "--out", tmp_path / "l.csv")
    scenario = alcal.Scenario.from_file(str(path))
    assert scenario.stem == "backlash" and scenario.true_robot().has_nongeometric_errors
    q, poses = scenario.sample(30, seed=5)
    assert csv_text([f"q{j}" for j in range(7)] + ["x", "y", "z", "qw", "qx", "qy", "qz"],
                    np.hstack([q, poses])) == (tmp_path / "l.csv").read_text()
    # Backlash: the order of the visits matters, so measuring in another order differs.
    measured = scenario.measure(q, seed=5)
    assert not np.array_equal(scenario.measure(q[::-1], seed=5)[::-1], measured)


def test_identify_writes_the_cli_robot_and_explains_the_poses(cli, robot, tmp_path):
    true = robot.perturb(seed=8, sigma_a=0.5, sigma_d=0.5, sigma_alpha=0.1, sigma_offset=0.1)
    q = robot.sample(60, seed=2)
    poses = true.fk(q)
    write_labeled(tmp_path / "l.csv", q, poses)
    cli("identify", "--labeled", tmp_path / "l.csv", "--out", tmp_path / "id.toml")
    result = robot.identify(q, poses)
    assert result.robot.to_toml() == (tmp_path / "id.toml").read_text()
    assert 0 < result.rank <= result.parameters
    # Independent check: the identified chain reproduces the measured positions.
    assert np.abs(result.robot.fk(q)[:, :3] - poses[:, :3]).max() < 1e-6
    assert robot.identify(q, poses, active_only=True).parameters < result.parameters


def test_pose_errors_are_the_thesis_metrics(robot):
    q = robot.sample(20, seed=1)
    truth = robot.fk(q)
    shifted = truth.copy()
    shifted[:, 0] += 3.0
    e = alcal.pose_errors(shifted, truth)
    assert e["position_mm"] == pytest.approx(3.0, abs=1e-12)
    assert e["angular_rad"] == pytest.approx(0.0, abs=1e-7)
    assert e["geodesic_deg"] == pytest.approx(0.0, abs=1e-5)



def test_identify_with_joint_errors_writes_the_cli_robot(cli, data_dir, tmp_path):
    """Compliance and harmonics through Python give the robot file the CLI writes."""
    scenario = alcal.Scenario.from_file(str(data_dir / "scenarios" / "compliant.toml"))
    q, poses = scenario.sample(120, seed=3)
    write_labeled(tmp_path / "l.csv", q, poses)
    r = cli("identify", "--labeled", tmp_path / "l.csv", "--compliance", "lumped", "--harmonics", "1",
            "--out", tmp_path / "id.toml")
    nominal = alcal.Robot.from_file(str(data_dir / "icub_right_arm.toml"))
    result = nominal.identify(q, poses, compliance="lumped", harmonics=1)
    assert result.robot.to_toml() == (tmp_path / "id.toml").read_text()
    # The combinations it cannot separate, as the CLI prints them.
    printed = [line.split(": ", 1)[1] for line in r.stdout.splitlines()
               if line.startswith("  unidentifiable direction ")]
    assert printed
    assert printed == [" ".join(f"{w:+.2f} {name}" for name, w in d) for d in result.unidentifiable]
    assert "[joint_errors]" in result.robot.to_toml()
    plain = nominal.identify(q, poses)
    assert result.rms_position_mm < plain.rms_position_mm
    with pytest.raises(ValueError, match="unknown compliance form 'soft'"):
        nominal.identify(q, poses, compliance="soft")


def test_identify_with_gear_harmonics_writes_the_cli_robot(cli, data_dir, tmp_path):
    """Harmonics of the motors' angles through Python give the robot file the CLI writes."""
    scenario = alcal.Scenario.from_file(str(data_dir / "scenarios" / "compliant.toml"))
    q, poses = scenario.sample(120, seed=4)
    write_labeled(tmp_path / "l.csv", q, poses)
    ratios = [100, 0, 0, 120, 0, 0, 50]
    cli("identify", "--labeled", tmp_path / "l.csv", "--gear-harmonics", "1", "--gear-ratios",
        ",".join(str(n) for n in ratios), "--out", tmp_path / "id.toml")
    nominal = alcal.Robot.from_file(str(data_dir / "icub_right_arm.toml"))
    result = nominal.identify(q, poses, gear_harmonics=1, gear_ratios=ratios)
    assert result.robot.to_toml() == (tmp_path / "id.toml").read_text()
    assert 'name = "j3 gear cos q"' in result.robot.to_toml()
    with pytest.raises(ValueError, match="gear_ratios are not given"):
        nominal.identify(q, poses, gear_harmonics=1)


def test_identify_with_joint_compliance_writes_the_cli_robot(cli, data_dir, tmp_path):
    """One compliance a joint, from the links' known loads, as the CLI identifies it."""
    import re
    text = (data_dir / "icub_right_arm.toml").read_text()
    loaded = re.sub(r"(\nmax = [^\n]*)", r"\1\nmass_kg = 0.4\ncom_mm = [0, 0, 10]", text)
    (tmp_path / "loaded.toml").write_text(loaded)
    scenario = alcal.Scenario.from_file(str(data_dir / "scenarios" / "compliant.toml"))
    q, poses = scenario.sample(80, seed=5)
    write_labeled(tmp_path / "l.csv", q, poses)
    cli("identify", "--robot", tmp_path / "loaded.toml", "--labeled", tmp_path / "l.csv",
        "--compliance", "joints", "--out", tmp_path / "id.toml")
    result = alcal.Robot.from_file(str(tmp_path / "loaded.toml")).identify(q, poses, compliance="joints")
    assert result.robot.to_toml() == (tmp_path / "id.toml").read_text()
    assert 'name = "j6 compliance"' in result.robot.to_toml()
    with pytest.raises(ValueError, match="needs the links' masses"):
        alcal.Robot.from_file(str(data_dir / "icub_right_arm.toml")).identify(q, poses, compliance="joints")
