"""Models from Python: training, prediction and files equal the CLI's; MC dropout is what McD ranks."""

import pickle

import numpy as np
import pytest

import alcal
from conftest import dataset_text, read_csv, write_configs, write_labeled


@pytest.fixture(scope="module")
def labeled(robot):
    q = robot.sample(80, seed=6)
    return q, robot.fk(q)


def test_train_writes_the_cli_model_file(cli, labeled, tmp_path):
    q, poses = labeled
    write_labeled(tmp_path / "T.csv", q, poses)
    cli("train", "--labeled", tmp_path / "T.csv", "--epochs", 3, "--seed", 1, "--out", tmp_path / "cli.alm")
    epochs = []
    model = alcal.train(q, poses, seed=1, epochs=3, progress=lambda e: epochs.append(e["epoch"]))
    assert epochs == [1, 2, 3]
    model.save(str(tmp_path / "py.alm"))
    assert (tmp_path / "py.alm").read_bytes() == (tmp_path / "cli.alm").read_bytes()
    # Continued training (the preset's calibration settings) and a hybrid model, likewise.
    cli("train", "--labeled", tmp_path / "T.csv", "--model", tmp_path / "cli.alm", "--epochs", 2, "--seed", 2,
        "--out", tmp_path / "cli2.alm")
    alcal.train(q, poses, seed=2, epochs=2, model=model).save(str(tmp_path / "py2.alm"))
    assert (tmp_path / "py2.alm").read_bytes() == (tmp_path / "cli2.alm").read_bytes()
    robot = alcal.Robot.icub_right_arm()
    robot.save(str(tmp_path / "base.toml"))
    cli("train", "--labeled", tmp_path / "T.csv", "--hybrid", tmp_path / "base.toml", "--epochs", 2, "--seed", 3,
        "--out", tmp_path / "cli3.alm")
    hybrid = alcal.train(q, poses, seed=3, epochs=2, hybrid=robot)
    hybrid.save(str(tmp_path / "py3.alm"))
    assert (tmp_path / "py3.alm").read_bytes() == (tmp_path / "cli3.alm").read_bytes()
    assert hybrid.hybrid and hybrid.base_robot.to_toml() == robot.to_toml() and not model.hybrid


def test_predict_gives_the_cli_file_and_the_same_bits_for_any_thread_count(cli, robot, labeled, tmp_path):
    q, poses = labeled
    model = alcal.train(q, poses, seed=1, epochs=2)
    model.save(str(tmp_path / "m.alm"))
    test_q = robot.sample(150, seed=12)
    write_configs(tmp_path / "in.csv", test_q)
    cli("predict", "--model", tmp_path / "m.alm", "--in", tmp_path / "in.csv", "--out", tmp_path / "p.csv")
    predicted = model.predict(test_q)
    assert dataset_text(test_q, predicted) == (tmp_path / "p.csv").read_text()
    assert np.array_equal(model.predict(test_q, threads=2), predicted)
    cli("predict", "--clip", "--model", tmp_path / "m.alm", "--in", tmp_path / "in.csv", "--out", tmp_path / "c.csv")
    assert dataset_text(test_q, model.predict(test_q, clip=True)) == (tmp_path / "c.csv").read_text()
    # Unit quaternions with qw >= 0, as the CLI promises.
    assert np.allclose(np.linalg.norm(predicted[:, 3:], axis=1), 1) and (predicted[:, 3] >= 0).all()


def test_model_files_and_pickles_round_trip(labeled, tmp_path):
    q, poses = labeled
    model = alcal.train(q, poses, seed=4, epochs=1)
    model.save(str(tmp_path / "a.alm"))
    loaded = alcal.Model.load(str(tmp_path / "a.alm"))
    loaded.save(str(tmp_path / "b.alm"))
    assert (tmp_path / "a.alm").read_bytes() == (tmp_path / "b.alm").read_bytes()
    clone = pickle.loads(pickle.dumps(model))
    assert np.array_equal(clone.predict(q), model.predict(q))
    assert model.joints == 7 and model.layer_sizes == [7, 256, 128, 64, 7]


def _xoshiro_first_key(seed):
    """The first 64-bit output of the engine's Rng(seed), written independently (SplitMix64 + xoshiro256**)."""
    m = (1 << 64) - 1

    def mix(z):
        z = (z + 0x9E3779B97F4A7C15) & m
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & m
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & m
        return z ^ (z >> 31)

    s, z = [], seed
    for _ in range(4):
        z = (z + 0x9E3779B97F4A7C15) & m
        s.append(mix((z - 0x9E3779B97F4A7C15) & m))
    rotl = lambda x, k: ((x << k) | (x >> (64 - k))) & m
    return (rotl((s[1] * 5) & m, 7) * 9) & m


def test_mc_dropout_ranks_the_pool_as_the_mcd_selector(robot, labeled):
    q, poses = labeled
    model = alcal.train(q, poses, seed=5, epochs=2)
    pool = robot.sample(400, seed=13)
    key = _xoshiro_first_key(21)  # McD draws its dropout key first from the selector's stream
    u = model.uncertainty(pool, key=key)
    assert u.shape == (400,) and (u > 0).all()
    expected = np.lexsort((np.arange(400), -u))[:12]  # largest first, ties to the lower index
    assert np.array_equal(alcal.select("mcd", pool, 12, model=model, seed=21), expected)
    mean, std = model.mc_predict(pool, key=key)
    assert mean.shape == std.shape == (400, 7) and (std >= 0).all()
    assert np.array_equal(model.mc_predict(pool, key=key, threads=2)[1], std)
    # Dropout averages towards the deterministic network: the MC mean is near predict's pose.
    assert np.median(np.abs(mean[:, :3] - model.predict(pool)[:, :3])) < 50
    # Another key, other masks.
    assert not np.array_equal(model.mc_predict(pool, key=key + 1)[1], std)
