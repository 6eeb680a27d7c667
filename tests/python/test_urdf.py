"""URDF robots from Python: the CLI's chain (alcal --robot X.urdf --base --tip), its bytes and its errors."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest

import alcal
from conftest import csv_text, dataset_text, write_configs, write_labeled
from test_calibrate import CLI_QUICK, QUICK, results_text

TIP = "panda_hand_tcp"


@pytest.fixture(scope="module")
def panda_path(data_dir):
    return str(data_dir / "franka_panda.urdf")


@pytest.fixture(scope="module")
def panda(panda_path):
    return alcal.Robot.from_file(panda_path, tip=TIP)


def rotation_from_rpy(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def rotation_about(axis, angle):
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def urdf_path_joints(path, base, tip):
    """The joints from base to tip, read with Python's XML parser (not urdfdom)."""
    by_child = {j.find("child").get("link"): j for j in ET.parse(path).getroot().iter("joint")}
    joints, link = [], tip
    while link != base:
        joints.append(by_child[link])
        link = joints[-1].find("parent").get("link")
    return joints[::-1]


def reference_fk(path, base, tip, q_deg):
    """Position [mm] and rotation of the tip: the URDF's transforms multiplied out in NumPy."""
    R, t, j = np.eye(3), np.zeros(3), 0
    for joint in urdf_path_joints(path, base, tip):
        origin = joint.find("origin")
        t = t + R @ (np.array([float(v) for v in origin.get("xyz").split()]) * 1000)
        R = R @ rotation_from_rpy(*[float(v) for v in origin.get("rpy").split()])
        if joint.get("type") != "fixed":
            axis = [float(v) for v in joint.find("axis").get("xyz").split()]
            R = R @ rotation_about(axis, np.radians(q_deg[j]))
            j += 1
    return t, R


def rotation_from_quaternion(w, x, y, z):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def test_a_urdf_chain_has_the_files_joints_and_limits(panda, panda_path):
    moving = [j for j in urdf_path_joints(panda_path, "panda_link0", TIP) if j.get("type") != "fixed"]
    assert panda.dof == len(moving) == 7
    np.testing.assert_allclose(panda.lower, [np.degrees(float(j.find("limit").get("lower"))) for j in moving],
                               rtol=1e-15)
    np.testing.assert_allclose(panda.upper, [np.degrees(float(j.find("limit").get("upper"))) for j in moving],
                               rtol=1e-15)
    links = panda.links
    assert [l["shape"] for l in links] == ["origin"] * 8  # 7 joints and the tool frame
    assert [l["fixed"] for l in links] == [False] * 7 + [True]
    for link, joint in zip(links, moving):  # no fixed joint before a moving one on the Panda
        np.testing.assert_allclose(link["xyz"], [float(v) * 1000 for v in joint.find("origin").get("xyz").split()],
                                   atol=1e-12)
        np.testing.assert_allclose(link["rpy"], np.degrees([float(v) for v in joint.find("origin").get("rpy").split()]),
                                   atol=1e-12)
        assert link["axis"] == [0.0, 0.0, 1.0] and link["prismatic"] is False


def test_urdf_fk_gives_the_cli_file_byte_for_byte_and_the_files_transforms(cli, panda, panda_path, tmp_path):
    q = panda.sample(200, seed=5)
    cli("sample", "--robot", panda_path, "--tip", TIP, "--n", 200, "--seed", 5, "--out", tmp_path / "s.csv")
    assert csv_text([f"q{j}" for j in range(7)], q) == (tmp_path / "s.csv").read_text()
    write_configs(tmp_path / "q.csv", q)
    cli("fk", "--robot", panda_path, "--tip", TIP, "--in", tmp_path / "q.csv", "--out", tmp_path / "fk.csv")
    poses = panda.fk(q)
    assert dataset_text(q, poses) == (tmp_path / "fk.csv").read_text()
    assert np.array_equal(panda.fk(q, threads=2), poses)
    # An independent reference: the file's origins and axes multiplied out here.
    for row, pose in zip(q[:20], poses[:20]):
        t, R = reference_fk(panda_path, "panda_link0", TIP, row)
        np.testing.assert_allclose(pose[:3], t, rtol=0, atol=1e-9)
        np.testing.assert_allclose(rotation_from_quaternion(*pose[3:]), R, rtol=0, atol=1e-12)
    # Another base: the chain from panda_link2 on (5 joints).
    sub = alcal.Robot.from_file(panda_path, base="panda_link2", tip="panda_hand")
    assert sub.dof == 5
    t, R = reference_fk(panda_path, "panda_link2", "panda_hand", q[0, 2:])
    np.testing.assert_allclose(sub.fk(q[0, 2:])[:3], t, rtol=0, atol=1e-9)


def engine_message(cli, args):
    r = cli(*args, ok=False)
    assert r.returncode != 0
    return r.stderr


@pytest.mark.parametrize("links, message", [
    (dict(tip="nope"), "tip link 'nope' is not a <link> of the file"),
    (dict(base="nowhere", tip=TIP), "base link 'nowhere' is not a <link> of the file"),
    (dict(base=TIP, tip="panda_link0"), "is not below base link"),
    (dict(tip="panda_link0"), "is the base link"),
    (dict(), "has 3 leaf links"),  # the hand, two fingers: no default tip
    (dict(tip="panda_leftfinger"), "joint 'panda_finger_joint1' is prismatic"),
])
def test_bad_links_are_value_errors_with_the_engines_message(cli, panda_path, tmp_path, links, message):
    with pytest.raises(ValueError) as e:
        alcal.Robot.from_file(panda_path, **links)
    assert message in str(e.value) and str(e.value).startswith(panda_path)
    flags = [a for k, v in links.items() for a in ("--" + k, v)]
    write_configs(tmp_path / "q.csv", np.zeros((1, 7)))
    assert str(e.value) in engine_message(cli, ["fk", "--robot", panda_path, *flags, "--in", tmp_path / "q.csv"])


def test_base_and_tip_need_a_urdf_file_and_the_file_must_exist(data_dir, tmp_path):
    with pytest.raises(ValueError, match=r"base and tip choose the chain of a URDF robot \(a .urdf file\); .*"
                                         r"icub_right_arm.toml is not one"):
        alcal.Robot.from_file(str(data_dir / "icub_right_arm.toml"), tip=TIP)
    with pytest.raises(OSError, match="missing.urdf"):
        alcal.Robot.from_file(str(tmp_path / "missing.urdf"))
    (tmp_path / "broken.urdf").write_text("<robot name='x'><link name='a'/>")
    with pytest.raises(ValueError, match="broken.urdf:1: malformed XML"):
        alcal.Robot.from_file(str(tmp_path / "broken.urdf"))
    with pytest.raises(ValueError, match="path: empty"):
        alcal.Robot.from_file("")
    with pytest.raises(ValueError, match="base and tip choose the chain of a URDF robot"):
        alcal.calibrate(base="panda_link0", method="random", as_frame=False, **QUICK)


def test_a_urdf_calibration_gives_the_cli_results_file(cli, panda_path, tmp_path):
    # A true robot written as URDF by the CLI, read back by both with the same --tip.
    cli("perturb", "--robot", panda_path, "--tip", TIP, "--seed", 3, "--sigma-a", 0.5, "--sigma-offset", 0.2,
        "--out", tmp_path / "true.urdf")
    common = ["--robot", panda_path, "--tip", TIP, "--true-robot", tmp_path / "true.urdf", "--method", "gsx"]
    cli("calibrate", *common, *CLI_QUICK, "--out", tmp_path / "r.csv")
    r = alcal.calibrate(robot=panda_path, tip=TIP, true_robot=str(tmp_path / "true.urdf"), method="gsx",
                        as_frame=False, **QUICK)
    assert results_text(r) == (tmp_path / "r.csv").read_text()
    assert r["n_train"].tolist() == [0, 8, 16]


def test_an_identified_urdf_robot_is_written_into_its_file_as_the_cli_writes_it(cli, panda, panda_path, tmp_path):
    cli("perturb", "--robot", panda_path, "--tip", TIP, "--seed", 6, "--sigma-a", 0.5, "--sigma-offset", 0.2,
        "--out", tmp_path / "true.urdf")
    true = alcal.Robot.from_file(str(tmp_path / "true.urdf"), tip=TIP)
    q = panda.sample(40, seed=2)
    poses = true.fk(q)
    write_labeled(tmp_path / "l.csv", q, poses)
    cli("identify", "--robot", panda_path, "--tip", TIP, "--labeled", tmp_path / "l.csv", "--out", tmp_path / "id.urdf")
    identified = panda.identify(q, poses).robot
    identified.save(str(tmp_path / "py.urdf"), urdf=panda_path, tip=TIP)
    assert (tmp_path / "py.urdf").read_text() == (tmp_path / "id.urdf").read_text()
    assert identified.to_urdf(panda_path, tip=TIP) == (tmp_path / "id.urdf").read_text()
    # The file reads back to a robot that explains the measured poses (independent of the CLI).
    back = alcal.Robot.from_file(str(tmp_path / "py.urdf"), tip=TIP)
    assert np.abs(back.fk(q)[:, :3] - poses[:, :3]).max() < 1e-6
    with pytest.raises(ValueError, match="give urdf="):
        identified.save(str(tmp_path / "x.urdf"))
    with pytest.raises(ValueError, match="URDF joints, which a DH robot file cannot hold"):
        identified.save(str(tmp_path / "x.toml"))
    assert not (tmp_path / "x.urdf").exists() and not (tmp_path / "x.toml").exists()
