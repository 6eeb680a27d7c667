"""Shared fixtures of the Python suite: the CLI to compare with, the data folder, CSV helpers.

Run through ctest (python/CMakeLists.txt sets ALCAL_CLI, ALCAL_DATA_DIR and PYTHONPATH), or by hand:
  PYTHONPATH=build/python ALCAL_CLI=build/alcal ALCAL_DATA_DIR=data /usr/bin/python3 -m pytest tests/python
"""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import alcal

RAD_PER_DEG = np.pi / 180.0  # the CSV reader's constant: pi / 180 rounded once


def _required_env(name):
    value = os.environ.get(name)
    if not value:
        raise RuntimeError(f"{name} is not set (run the suite through ctest, or see conftest.py)")
    return value


@pytest.fixture(scope="session")
def cli():
    path = _required_env("ALCAL_CLI")

    def run(*args, ok=True):
        r = subprocess.run([path, *map(str, args)], capture_output=True, text=True)
        if ok and r.returncode != 0:
            raise AssertionError(f"alcal {' '.join(map(str, args))} failed:\n{r.stderr}")
        return r

    return run


@pytest.fixture(scope="session")
def data_dir():
    return Path(_required_env("ALCAL_DATA_DIR"))


@pytest.fixture(scope="session")
def robot():
    return alcal.Robot.icub_right_arm()


def g17(v):
    """A number as the CLI writes it (printf %.17g)."""
    return "%.17g" % v


def csv_text(header, rows):
    """CSV text as the CLI's writer formats it: a header line, then %.17g cells."""
    lines = [",".join(header)]
    lines += [",".join(g17(v) for v in row) for row in rows]
    return "\n".join(lines) + "\n"


def config_header(dof):
    return [f"q{j}" for j in range(dof)]


POSE_HEADER = ["x", "y", "z", "qw", "qx", "qy", "qz"]


def write_configs(path, q):
    Path(path).write_text(csv_text(config_header(q.shape[1]), q))


def write_labeled(path, q, poses):
    Path(path).write_text(csv_text(config_header(q.shape[1]) + POSE_HEADER, np.hstack([q, poses])))


def read_csv(path):
    """(header, values) of a CLI CSV file; float() of %.17g text is the exact double."""
    lines = Path(path).read_text().splitlines()
    header = lines[0].split(",")
    values = np.array([[float(c) for c in line.split(",")] for line in lines[1:]], dtype=np.float64)
    return header, values


def dataset_text(q_deg, poses=None):
    """What the CLI writes for configurations read from degrees: the radians it computes, back in degrees."""
    q_out = (np.asarray(q_deg) * RAD_PER_DEG) / RAD_PER_DEG
    if poses is None:
        return csv_text(config_header(q_out.shape[1]), q_out)
    return csv_text(config_header(q_out.shape[1]) + POSE_HEADER, np.hstack([q_out, poses]))
