"""The package: its stubs cover the API, every call is documented, and `cmake --install` gives an importable tree."""

import ast
import inspect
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
    out = subprocess.run([sys.executable, "-c", "import alcal; print(alcal.__file__); "
                          "print(alcal.Robot.icub_right_arm().fk([0, 10, 0, 20, 0, 0, 0])[0])"],
                         check=True, capture_output=True, text=True, env=env, cwd=tmp_path).stdout.split()
    assert out[0].startswith(str(site))
    assert float(out[1]) == alcal.Robot.icub_right_arm().fk([0, 10, 0, 20, 0, 0, 0])[0]


def test_the_example_script_calibrates_a_scenario(tmp_path):
    script = Path(__file__).resolve().parents[2] / "docs" / "examples" / "calibrate_scenario.py"
    scenario = Path(os.environ["ALCAL_DATA_DIR"]) / "scenarios" / "geometric.toml"
    r = subprocess.run([sys.executable, str(script), "--scenario", str(scenario), "--methods", "gsx", "--batch", "5",
                        "--iterations", "1", "--quick", "--out", str(tmp_path / "e.png")],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    rows = [line.split() for line in r.stdout.splitlines()]
    assert [row[1] for row in rows] == ["0", "5"] and all(row[0] == "gsx" for row in rows)
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "matplotlib is not installed" in r.stderr
    else:
        assert (tmp_path / "e.png").stat().st_size > 0
