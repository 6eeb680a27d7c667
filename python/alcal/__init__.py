"""alcal from Python: active-learning self-calibration of robot arms.

The same C++ engine as the ``alcal`` command line, with NumPy arrays in and out.
Angles are in degrees and lengths in millimetres, as on the command line.
Configurations are arrays of shape (N, dof), poses arrays of shape (N, 7):
x, y, z [mm], qw, qx, qy, qz. Bad input raises ValueError (bad values, shapes,
unknown names), TypeError (a non-numeric array) or OSError (a file that cannot be
read or is malformed), carrying the engine's message.

    import alcal
    robot = alcal.Robot.icub_right_arm()
    pool = robot.sample(2000, seed=1)
    picks = alcal.select("gsx", pool, 10, seed=2)
    records = alcal.calibrate({"scenario": "data/scenarios/geometric.toml",
                               "method": "gsx", "batch": 25, "iterations": 4})

See docs/python.md for the tour.
"""

import numpy as _np

from ._alcal import (
    Cell,
    CellIdentification,
    Identification,
    Model,
    Robot,
    Scenario,
    TrueRobot,
    __version__,
    eval,
    identify,
    pose_errors,
    presets,
    report,
    query,
    select,
    selection_methods,
    train,
)
from ._alcal import _calibrate

__all__ = [
    "Cell",
    "CellIdentification",
    "Identification",
    "Model",
    "Robot",
    "Scenario",
    "TrueRobot",
    "calibrate",
    "eval",
    "identify",
    "pose_errors",
    "presets",
    "report",
    "query",
    "select",
    "selection_methods",
    "train",
]

_TEXT_COLUMNS = ("method", "mode", "stopped_by", "scenario", "model", "regime")


def calibrate(settings=None, *, progress=None, as_frame=None, **kwargs):
    """Runs an active-learning calibration of a simulated robot (as ``alcal calibrate``).

    settings: a dict of the CLI's options named without dashes (``--pool-size`` is
      ``pool_size``); keyword arguments add to it. The defaults are the CLI's:
      preset='default', method='auto', mode='pool', batch=250, iterations=5,
      pool_size=20000, reps=1, seed=1, model_kind='mlp', threads=1. ``robot``,
      ``true_robot`` and ``scenario`` take a file path or a Robot / TrueRobot /
      Scenario; ``base`` and ``tip`` choose the chain of URDF robot files (the CLI's
      --base, --tip; ``robot`` must then be a .urdf path). Other settings: noise_pos, noise_rot, hybrid_base, compliance, harmonics,
      gear_harmonics, gear_ratios, payload_kg, payload_com, pose_counts, evals,
      seconds, optimizer, normalize, route, diverse_m, uncertainty_weight,
      movement_penalty, max_poses, target_mm, plateau, plateau_batches,
      uncertainty_below, pretrain_samples, pretrain_epochs, train_epochs,
      replay_ratio, train_steps, features, ridge, bait_targets. An unknown name
      raises ValueError listing them.
    progress: called with a dict (repetition, repetitions, iteration, iterations,
      epoch, epochs, stage) as the run goes on; an exception it raises, or Ctrl-C,
      stops the run.
    as_frame: True for a pandas DataFrame, False for a dict of NumPy arrays; None
      (default) gives a DataFrame when pandas is installed.

    Returns one row per (repetition, iteration), iteration 0 being the pretrained
    model: the columns of the CLI's results file (method, mode, batch, pool, rep,
    iteration, n_train, position_mm, angular_rad, geodesic_deg, travel_deg,
    validation_mm, uncertainty, stopped_by, scenario, model), the dh model's linearized
    prediction (predicted_mm, predicted_rms_mm) and the timing file's columns
    (select_s, label_s, train_s, eval_s).

    On target rows (docs/measurements.md): ``replay`` (a measurement CSV's path, with
    ``robot``, ``base``, ``tip``, ``cell`` (a Cell or a cell file), ``test_fraction``,
    ``reject_sigma``, ``length_unit``) runs the loop on a recorded log as
    ``alcal calibrate --replay``; a ``scenario`` with a cell runs it through that
    simulated cell. Both default to model_kind='dh' and return one row per (repetition,
    batch) with the columns of that results file: method, model, rep, iteration, poses,
    rows, rejected, rank, parameters, test_rows, mean_mm, rms_mm, p95_mm, max_mm,
    mean_deg, p95_deg, max_deg, regime, lack_of_fit, then select_s and fit_s.
    """
    merged = dict(settings or {})
    merged.update(kwargs)
    columns = _calibrate(merged, progress)
    for name in _TEXT_COLUMNS:
        if name in columns:
            columns[name] = _np.array(columns[name], dtype=str)
    if as_frame is None or as_frame:
        try:
            import pandas
        except ImportError:
            if as_frame:
                raise
        else:
            return pandas.DataFrame(columns)
    return columns
