"""The package: its stubs cover the API, every call is documented, and `cmake --install` gives an importable tree."""

import ast
import inspect
import json
import os
import subprocess
import sys
from pathlib import Path

import alcal


def _stub():
    return ast.parse((Path(alcal.__file__).parent / "__init__.pyi").read_text())


def test_the_stubs_declare_every_public_name_and_member():
    tree = _stub()
    top = {n.name: n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    for name in alcal.__all__:
        assert name in top, f"{name} is missing from __init__.pyi"
        obj = getattr(alcal, name)
        if inspect.isclass(obj):
            declared = {n.name for n in top[name].body if isinstance(n, ast.FunctionDef)}
            public = {m for m in vars(obj) if not m.startswith("_")}
            assert public <= declared, f"{name}: {sorted(public - declared)} missing from the stubs"


def test_every_call_has_a_docstring_with_its_signature():
    for name in alcal.__all__:
        obj = getattr(alcal, name)
        assert obj.__doc__ and len(obj.__doc__) > 30, name
        if inspect.isclass(obj):
            for member, value in vars(obj).items():
                if not member.startswith("_"):
                    assert getattr(value, "__doc__", None), f"{name}.{member} has no docstring"
    # help(alcal.select) names the parameters and says what comes back.
    assert "select(method: str, pool: object, k: int, *, measured: object = None" in alcal.select.__doc__
    assert "Returns the picked pool row indices" in alcal.select.__doc__


def test_cmake_install_gives_a_tree_that_python_imports(tmp_path):
    build = Path(os.environ["ALCAL_BUILD_DIR"])
    cache = (build / "CMakeCache.txt").read_text()
    rel = next(line.split("=", 1)[1] for line in cache.splitlines() if line.startswith("ALCAL_PYTHON_INSTALL_DIR:"))
    subprocess.run([os.environ["ALCAL_CMAKE"], "--install", str(build), "--prefix", str(tmp_path), "--component",
                    "python"], check=True, capture_output=True)
    site = tmp_path / rel
    env = dict(os.environ, PYTHONPATH=str(site))
    out = subprocess.run([sys.executable, "-c", "import sys, alcal; print(alcal.__file__); "
                          "print(alcal.Robot.icub_right_arm().fk([0, 10, 0, 20, 0, 0, 0])[0]); print(*sys.path)"],
                         check=True, capture_output=True, text=True, env=env, cwd=tmp_path).stdout.split()
    assert out[0].startswith(str(site))
    assert float(out[1]) == alcal.Robot.icub_right_arm().fk([0, 10, 0, 20, 0, 0, 0])[0]
    assert not any(p.startswith(str(build)) for p in out[2:]), "the build tree is on the installed run's path"


EXAMPLE = Path(__file__).resolve().parents[2] / "docs" / "examples" / "calibrate_scenario.py"

# A stand-in for matplotlib (python3-matplotlib pulls scipy, sympy and 40 packages, too heavy
# for CI): it records the example's plot calls and "saves" them as JSON at the figure's path.
FAKE_PYPLOT = """
import json
class _Axes:
    def __init__(self):
        self.lines, self.labels = [], {}
    def plot(self, x, y, **kw):
        self.lines.append({"x": [int(v) for v in x], "y": [float(v) for v in y], "label": kw.get("label")})
    def set_xlabel(self, s): self.labels["x"] = s
    def set_ylabel(self, s): self.labels["y"] = s
    def set_yscale(self, s): self.labels["yscale"] = s
    def set_title(self, s): self.labels["title"] = s
    def legend(self): pass
class _Figure:
    def __init__(self, ax): self.ax = ax
    def tight_layout(self): pass
    def savefig(self, path, dpi=None):
        with open(path, "w") as f:
            json.dump({"lines": self.ax.lines, "labels": self.ax.labels}, f)
def subplots(figsize=None):
    ax = _Axes()
    return _Figure(ax), ax
"""


def package_dir():
    return str(Path(alcal.__file__).parents[1])


def run_example(tmp_path, *extra, env=None):
    scenario = Path(os.environ["ALCAL_DATA_DIR"]) / "scenarios" / "geometric.toml"
    r = subprocess.run([sys.executable, str(EXAMPLE), "--scenario", str(scenario), "--methods", "random,gsx",
                        "--batch", "5", "--iterations", "1", "--quick", "--out", str(tmp_path / "e.png"), *extra],
                       capture_output=True, text=True, cwd=tmp_path, env=env)
    assert r.returncode == 0, r.stderr
    return r


def test_the_example_script_calibrates_a_scenario_and_prints_without_matplotlib(tmp_path):
    # Without matplotlib (an import of it fails, installed or not): the table, and no figure.
    (tmp_path / "hide").mkdir()
    (tmp_path / "hide" / "matplotlib.py").write_text("raise ImportError('hidden by the test')\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path / "hide"), package_dir()]))
    r = run_example(tmp_path, env=env)
    rows = [line.split() for line in r.stdout.splitlines()]
    assert [(row[0], row[1]) for row in rows] == [("random", "0"), ("random", "5"), ("gsx", "0"), ("gsx", "5")]
    expected = alcal.calibrate(scenario=os.environ["ALCAL_DATA_DIR"] + "/scenarios/geometric.toml", method="gsx",
                               batch=5, iterations=1, seed=1, pool_size=200, pretrain_samples=100, pretrain_epochs=1,
                               train_epochs=1, as_frame=False)
    assert [float(row[3]) for row in rows[2:]] == [float("%.3f" % e) for e in expected["position_mm"]]
    assert "matplotlib is not installed" in r.stderr and not (tmp_path / "e.png").exists()


def test_the_example_script_plots_error_against_poses_with_matplotlib(tmp_path):
    (tmp_path / "fake" / "matplotlib").mkdir(parents=True)
    (tmp_path / "fake" / "matplotlib" / "__init__.py").write_text("def use(backend): pass\n")
    (tmp_path / "fake" / "matplotlib" / "pyplot.py").write_text(FAKE_PYPLOT)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path / "fake"), package_dir()]))
    r = run_example(tmp_path, env=env)
    figure = json.loads((tmp_path / "e.png").read_text())
    assert [line["label"] for line in figure["lines"]] == ["random", "gsx"]
    assert all(line["x"] == [0, 5] for line in figure["lines"])
    printed = [float(row.split()[3]) for row in r.stdout.splitlines()]
    assert [round(y, 3) for line in figure["lines"] for y in line["y"]] == printed
    assert figure["labels"]["title"] == alcal.Scenario.from_file(
        os.environ["ALCAL_DATA_DIR"] + "/scenarios/geometric.toml").name
    assert "wrote" in r.stderr
