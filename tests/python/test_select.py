"""Every selector from Python picks what `alcal select` picks on the same files."""

import numpy as np
import pytest

import alcal
from conftest import RAD_PER_DEG, g17, read_csv, write_configs, write_labeled

METHODS = ["random", "gsx", "igs", "mcd", "mcd-diverse", "maxdet", "bait", "lcmd", "auto"]


def test_the_registry_lists_the_methods_the_cli_accepts(cli):
    names = [m["name"] for m in alcal.selection_methods()]
    assert names == METHODS
    r = cli("select", "--method", "nope", "--k", 1, "--seed", 1, "--out", "unused.csv", ok=False)
    assert r.returncode != 0 and f"(valid: {', '.join(names)})" in r.stderr
    query = {m["name"] for m in alcal.selection_methods() if m["query"]}
    assert query == set(METHODS) - {"mcd-diverse"}


@pytest.fixture(scope="module")
def setup(robot, tmp_path_factory):
    d = tmp_path_factory.mktemp("select")
    pool = robot.sample(300, seed=5)
    tq = robot.sample(30, seed=6)
    tposes = robot.fk(tq)
    write_configs(d / "pool.csv", pool)
    write_labeled(d / "T.csv", tq, tposes)
    write_labeled(d / "pool_labeled.csv", pool, robot.fk(pool))
    model = alcal.train(tq, tposes, seed=1, epochs=2)
    model.save(str(d / "m.alm"))
    return d, pool, (tq, tposes), model


def _cli_picks(cli, d, *args):
    cli("select", *args, "--out", d / "picks.csv")
    return read_csv(d / "picks.csv")


@pytest.mark.parametrize("method", METHODS)
def test_pool_picks_equal_the_cli_index_column(cli, setup, robot, method):
    d, pool, measured, model = setup
    header, values = _cli_picks(cli, d, "--method", method, "--k", 6, "--seed", 2, "--pool", d / "pool.csv",
                                "--labeled", d / "T.csv", "--model", d / "m.alm", "--noise-pos", 0.2)
    picks = alcal.select(method, pool, 6, measured=measured, model=model, seed=2, noise_pos=0.2)
    assert picks.dtype == np.int64 and picks.shape == (6,)
    assert [g17(i) for i in picks] == [g17(v) for v in values[:, 0]]
    assert header[0] == "index" and len(set(picks.tolist())) == 6
    assert np.array_equal(alcal.select(method, pool, 6, measured=measured, model=model, seed=2, noise_pos=0.2,
                                       threads=2), picks)
    if method == "igs":  # the labels iGS measured while choosing are the simulated robot's, with noise
        assert header[-7:] == ["x", "y", "z", "qw", "qx", "qy", "qz"]


def test_options_pass_through_as_on_the_cli(cli, setup):
    d, pool, measured, model = setup
    base = ["--k", 8, "--seed", 3, "--pool", d / "pool.csv", "--labeled", d / "T.csv", "--model", d / "m.alm"]
    cases = [
        (["--method", "gsx", "--normalize", "--order", "route"], dict(method="gsx", normalize=True, order="route")),
        (["--method", "mcd-diverse", "--diverse-m", 20, "--uncertainty-weight", 0.5],
         dict(method="mcd-diverse", diverse_m=20, uncertainty_weight=0.5)),
        (["--method", "mcd", "--movement-penalty", 0.3], dict(method="mcd", movement_penalty=0.3)),
        (["--method", "igs", "--labels", d / "pool_labeled.csv"], dict(method="igs", labels="table")),
        (["--method", "maxdet", "--exchange", "--ridge", 0.01], dict(method="maxdet", exchange=True, ridge=0.01)),
        (["--method", "bait", "--features", "grad", "--sketch-dim", 64, "--bait-targets", 50],
         dict(method="bait", features="grad", sketch_dim=64, bait_targets=50)),
    ]
    labels = read_csv(d / "pool_labeled.csv")[1][:, 7:]
    for args, kw in cases:
        _, values = _cli_picks(cli, d, *args, *base)
        if kw.get("labels") == "table":
            kw["labels"] = labels
        method = kw.pop("method")
        picks = alcal.select(method, pool, 8, measured=measured, model=model, seed=3, **kw)
        assert [g17(i) for i in picks] == [g17(v) for v in values[:, 0]], args


def test_gsx_is_greedy_farthest_point_sampling(setup):
    # Independent reference (thesis Alg. 3.1): brute-force min distances in joint radians.
    _, pool, measured, _ = setup
    x = pool * RAD_PER_DEG
    ref = measured[0] * RAD_PER_DEG
    dmin = np.min(np.linalg.norm(x[:, None, :] - ref[None, :, :], axis=2), axis=1)
    expected = []
    for _ in range(10):
        n = int(np.argmax(dmin))
        expected.append(n)
        dmin = np.minimum(dmin, np.linalg.norm(x - x[n], axis=1))
        dmin[expected] = -np.inf
    assert alcal.select("gsx", pool, 10, measured=measured).tolist() == expected


def test_random_picks_are_distinct_and_seeded(setup):
    _, pool, _, _ = setup
    a = alcal.select("random", pool, 50, seed=7)
    assert len(set(a.tolist())) == 50 and a.min() >= 0 and a.max() < len(pool)
    assert np.array_equal(a, alcal.select("random", pool, 50, seed=7))
    assert not np.array_equal(a, alcal.select("random", pool, 50, seed=8))


@pytest.mark.parametrize("method", ["random", "gsx", "igs", "mcd"])
def test_query_mode_writes_the_cli_configurations(cli, setup, robot, method):
    d, _, measured, model = setup
    header, values = _cli_picks(cli, d, "--method", method, "--mode", "query", "--k", 3, "--seed", 4, "--evals", 150,
                                "--labeled", d / "T.csv", "--model", d / "m.alm")
    q = alcal.query(method, 3, measured=measured, model=model, seed=4, evals=150)
    assert q.shape == (3, 7)
    cli_text = (d / "picks.csv").read_text().splitlines()[1:]
    assert [",".join(g17(v) for v in row) for row in q] == [",".join(line.split(",")[:7]) for line in cli_text]
    assert (q >= robot.lower - 1e-9).all() and (q <= robot.upper + 1e-9).all()
