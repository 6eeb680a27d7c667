# Type stubs of the alcal package (the pybind11 extension alcal._alcal and alcal.calibrate).
# Angles in degrees, lengths in millimetres; configurations (N, dof), poses (N, 7).
from typing import Any, Callable, Literal, Mapping, Sequence, overload

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
IndexArray = npt.NDArray[np.int64]
Measured = tuple[ArrayLike, ArrayLike]

class Robot:
    """A serial robot arm: a chain of links with joint limits (DH links from TOML, URDF joints)."""
    @staticmethod
    def from_file(path: str, *, base: str | None = None, tip: str | None = None) -> Robot:
        """Loads a robot file: TOML, or URDF (.urdf) with the chain from link `base` to link `tip`."""
    @staticmethod
    def from_toml(text: str, source: str = "<string>") -> Robot:
        """Parses a robot description from TOML text."""
    @staticmethod
    def icub_right_arm() -> Robot:
        """The embedded iCub right arm (the CLI's default robot)."""
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def num_links(self) -> int: ...
    @property
    def lower(self) -> FloatArray:
        """Lower joint limits [deg], shape (dof,)."""
    @property
    def upper(self) -> FloatArray:
        """Upper joint limits [deg], shape (dof,)."""
    @property
    def links(self) -> list[dict[str, Any]]:
        """One dict per link: shape 'dh' (a, d, alpha) or 'origin' (xyz, rpy, axis), limits."""
    @property
    def base(self) -> FloatArray:
        """The fixed base transform, 4x4 (mm)."""
    def to_toml(self) -> str: ...
    def to_urdf(self, urdf: str, *, base: str | None = None, tip: str | None = None) -> str:
        """The URDF file `urdf` with its chain's joint origins rewritten to this robot."""
    def save(self, path: str, *, urdf: str | None = None, base: str | None = None, tip: str | None = None) -> None:
        """Writes a TOML DH table, or for a .urdf path the file `urdf` rewritten (to_urdf)."""
    def fk(self, q: ArrayLike, *, clamp: bool = False, threads: int = 1) -> FloatArray:
        """End-effector poses (N, 7) (or (7,)) of joint angles q [deg] (N, dof) (or (dof,))."""
    def sample(self, n: int, *, seed: int) -> FloatArray:
        """n configurations [deg] drawn uniformly within the limits, shape (n, dof)."""
    def perturb(self, *, seed: int, sigma_a: float = 0.0, sigma_d: float = 0.0, sigma_alpha: float = 0.0,
                sigma_offset: float = 0.0) -> Robot:
        """A copy with seeded Gaussian errors of a, d [mm], alpha, offset [deg]."""
    def identify(self, q: ArrayLike, poses: ArrayLike, *, active_only: bool = False,
                 orientation_weight: float = 100.0) -> Identification:
        """DH parameters identified from measured poses (Levenberg-Marquardt)."""

class Identification:
    """The result of Robot.identify."""
    @property
    def robot(self) -> Robot: ...
    @property
    def rank(self) -> int: ...
    @property
    def parameters(self) -> int: ...
    @property
    def iterations(self) -> int: ...
    @property
    def rms_position_mm(self) -> float: ...
    @property
    def rms_orientation_rad(self) -> float: ...
    @property
    def unidentifiable(self) -> list[list[tuple[str, float]]]: ...

class Cell:
    """The sensor stations' frames and the targets' offsets (docs/file-formats.md)."""
    def __init__(self) -> None: ...
    @staticmethod
    def from_file(path: str) -> Cell: ...
    @staticmethod
    def from_toml(text: str, source: str = "<string>") -> Cell: ...
    def to_toml(self) -> str: ...
    def save(self, path: str) -> None: ...
    @property
    def stations(self) -> list[dict[str, Any]]: ...
    @property
    def targets(self) -> list[dict[str, Any]]: ...

class CellIdentification:
    """The result of alcal.identify."""
    @property
    def robot(self) -> Robot: ...
    @property
    def cell(self) -> Cell: ...
    @property
    def rank(self) -> int: ...
    @property
    def estimated(self) -> int: ...
    @property
    def condition_number(self) -> float: ...
    @property
    def o1(self) -> float: ...
    @property
    def unidentifiable(self) -> list[dict[str, float]]: ...
    @property
    def rejected(self) -> list[str]: ...
    @property
    def still_joints(self) -> list[int]: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def rms_mm(self) -> float: ...
    @property
    def cell_toml(self) -> str: ...
    @property
    def report_json(self) -> str: ...

Measurements = str | Mapping[str, ArrayLike]

def identify(robot: str | Robot, measurements: Measurements, cell: Cell | None = None, *,
             base: str | None = None, tip: str | None = None, hold_kinematics: bool = False,
             reject_sigma: float = 4.0, loss: str = "huber", length_unit: str = "mm") -> CellIdentification:
    """The robot and the cell identified from measurements in the sensor's frame."""

def eval(robot: str | Robot, measurements: Measurements, cell: Cell, *, model: str | None = None,
         base: str | None = None, tip: str | None = None, length_unit: str = "mm") -> dict[str, FloatArray]:
    """Per-target errors through the cell (as alcal eval --measurements)."""

def report(out: str, robot: str | Robot | None = None, *, measurements: str | None = None,
           cell: str | None = None, model: str | None = None, observability: str | None = None,
           results: Sequence[str] = (), base: str | None = None, tip: str | None = None,
           length_unit: str = "mm") -> str:
    """Writes the calibration report (HTML and <stem>.json), as alcal report; returns the JSON."""

class TrueRobot:
    """The robot that is measured in a simulation (a Robot converts to one)."""
    def __init__(self, robot: Robot) -> None: ...
    @property
    def robot(self) -> Robot: ...
    @property
    def has_nongeometric_errors(self) -> bool: ...
    def measure(self, q: ArrayLike, *, seed: int = 1, noise_pos: float = 0.0, noise_rot: float = 0.0,
                clamp: bool = False) -> FloatArray:
        """Measured poses (N, 7) of q [deg], visited in row order, with noise [mm], [deg]."""
    def poses(self, q: ArrayLike, *, clamp: bool = False, threads: int = 1) -> FloatArray:
        """Noise-free true poses (N, 7) of q [deg]."""
    def sample(self, n: int, *, seed: int, noise_pos: float = 0.0,
               noise_rot: float = 0.0) -> tuple[FloatArray, FloatArray]:
        """(q [deg] (n, dof), poses (n, 7)) as `alcal sample --label --true-robot`."""

class Scenario:
    """A scenario file: nominal robot, true robot's errors, noise and seed."""
    @staticmethod
    def from_file(path: str) -> Scenario: ...
    @property
    def name(self) -> str: ...
    @property
    def stem(self) -> str: ...
    @property
    def nominal(self) -> Robot: ...
    @property
    def seed(self) -> int: ...
    @property
    def noise_pos(self) -> float: ...
    @property
    def noise_rot(self) -> float: ...
    def true_robot(self) -> TrueRobot: ...
    def measure(self, q: ArrayLike, *, seed: int = 1, clamp: bool = False) -> FloatArray:
        """Measured poses (N, 7) on the true robot with the scenario's noise."""
    def sample(self, n: int, *, seed: int) -> tuple[FloatArray, FloatArray]:
        """(q [deg] (n, dof), poses (n, 7)) as `alcal sample --scenario --label`."""

class Model:
    """A trained forward-kinematics model (.alm file)."""
    @staticmethod
    def load(path: str) -> Model: ...
    def save(self, path: str) -> None: ...
    @property
    def joints(self) -> int: ...
    @property
    def hybrid(self) -> bool: ...
    @property
    def base_robot(self) -> Robot | None: ...
    @property
    def layer_sizes(self) -> list[int]: ...
    @property
    def dropout(self) -> float: ...
    def predict(self, q: ArrayLike, *, robot: Robot | None = None, clamp: bool = False, threads: int = 1,
                clip: bool = False) -> FloatArray:
        """Predicted poses (N, 7) of q [deg]."""
    def mc_predict(self, q: ArrayLike, *, passes: int = 25, key: int = 0, robot: Robot | None = None,
                   clamp: bool = False, threads: int = 1) -> tuple[FloatArray, FloatArray]:
        """(mean, std), each (N, 7), of Monte-Carlo dropout passes."""
    def uncertainty(self, q: ArrayLike, *, passes: int = 25, key: int = 0, robot: Robot | None = None,
                    clamp: bool = False, threads: int = 1) -> FloatArray:
        """McD's utility of each configuration, shape (N,)."""

def train(q: ArrayLike, poses: ArrayLike, *, seed: int, model: Model | None = None, preset: str = "default",
          hybrid: Robot | None = None, robot: Robot | None = None, epochs: int | None = None,
          batch: int | None = None, lr: float | None = None, validation: Measured | None = None,
          patience: int = 0, threads: int = 1,
          progress: Callable[[dict[str, Any]], object] | None = None) -> Model:
    """Trains a model on measured poses (as `alcal train`)."""

def presets() -> list[str]:
    """Names of the learning-setting presets."""

def pose_errors(predicted: ArrayLike, truth: ArrayLike) -> dict[str, float]:
    """Mean position [mm], angular [rad] and geodesic [deg] errors."""

def selection_methods() -> list[dict[str, str | bool]]:
    """The selection methods the engine registers (name, needs_network, design, exchange, query, help)."""

def select(method: str, pool: ArrayLike, k: int, *, measured: Measured | None = None, model: Model | None = None,
           seed: int = 1, robot: Robot | None = None, labels: ArrayLike | None = None,
           true_robot: TrueRobot | Robot | None = None, noise_pos: float = 0.0, noise_rot: float = 0.0,
           normalize: bool = False, diverse_m: int = 0, uncertainty_weight: float = 1.0,
           movement_penalty: float = 0.0, threads: int = 1, clamp: bool = False, order: str = "pick",
           features: str = "auto", ridge: float = 1e-3, bait_targets: int = 2000,
           sketch_dim: int = 512, exchange: bool = False) -> IndexArray:
    """The k pool rows to measure next (pool-based active learning)."""

def query(method: str, k: int, *, measured: Measured | None = None, model: Model | None = None, seed: int = 1,
          robot: Robot | None = None, true_robot: TrueRobot | Robot | None = None, noise_pos: float = 0.0,
          noise_rot: float = 0.0, normalize: bool = False, movement_penalty: float = 0.0, evals: int = 2000,
          seconds: float = 0.0, optimizer: str = "direct", clamp: bool = False, order: str = "pick",
          features: str = "auto", ridge: float = 1e-3, bait_targets: int = 2000,
          sketch_dim: int = 512, exchange: bool = False) -> FloatArray:
    """k configurations [deg] synthesized with DIRECT (query-synthesis active learning)."""

@overload
def calibrate(settings: Mapping[str, Any] | None = None, *,
              progress: Callable[[dict[str, Any]], object] | None = None, as_frame: Literal[False],
              **kwargs: Any) -> dict[str, np.ndarray]:
    """The records as a dict of NumPy arrays (one per column)."""
@overload
def calibrate(settings: Mapping[str, Any] | None = None, *,
              progress: Callable[[dict[str, Any]], object] | None = None, as_frame: bool | None = None,
              **kwargs: Any) -> Any:
    """An active-learning calibration (as `alcal calibrate`): one row per (repetition, iteration),
    a pandas DataFrame when pandas is installed, else a dict of NumPy arrays. Settings as the
    CLI's options without dashes; base and tip choose URDF chains (--base, --tip)."""
