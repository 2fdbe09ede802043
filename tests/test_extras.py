"""Missing optional packages: each command says in one line which extra to install, before any work."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from ss2d_env.tools.extras import EXTRA_OF, MissingExtra, require

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).parent.parent
DIST = {"stable_baselines3": "stable-baselines3"}  # module -> distribution name, where they differ


def ss2d_without(blocked, *argv, cwd):
    """Run ``ss2d argv`` in a fresh interpreter in which importing any of ``blocked`` fails."""
    code = ("import sys\n"
            f"for name in {list(blocked)!r}:\n    sys.modules[name] = None\n"
            "from ss2d_env.cli import main\n"
            f"sys.exit(main({list(argv)!r}))\n")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=180, cwd=cwd,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})


CASES = {  # name -> (blocked modules, argv, the line's "<what> needs <module>", extra)
    "demo/matplotlib": (["matplotlib"], ["demo", "--cycles", "20", "--out", "out"], "ss2d demo needs matplotlib",
                        "render"),
    "train/torch": (["torch"], ["train", "--estimator", "dnn", "--data", "data", "--out", "out/m"],
                    "ss2d train needs torch", "torch"),
    "train/safetensors": (["safetensors"], ["train", "--estimator", "lstm", "--data", "data", "--out", "out/m"],
                          "ss2d train needs safetensors", "torch"),
    "pipeline/safetensors": (["safetensors"], ["pipeline", "--games", "2", "--cycles", "20", "--out", "out"],
                             "ss2d pipeline needs safetensors", "study"),
    "pipeline/matplotlib": (["matplotlib"], ["pipeline", "--games", "2", "--cycles", "20", "--out", "out"],
                            "ss2d pipeline needs matplotlib", "study"),
    "benchmark/torch": (["torch"], ["benchmark", "--data", "data", "--estimators", "helios,dnn", "--out", "out"],
                        "ss2d benchmark with a learned estimator needs torch", "torch"),
    "benchmark/matplotlib": (["matplotlib"], ["benchmark", "--data", "data", "--out", "out"],
                             "ss2d benchmark needs matplotlib", "render"),
    "replay/matplotlib": (["matplotlib"], ["rcg", "replay", str(ROOT / "tests/data/game1_first200.rcg.gz"),
                                           "--out", "out"], "ss2d rcg replay needs matplotlib", "render"),
    "compare-beliefs/torch": (["torch"], ["rcg", "compare-beliefs", "data", "--estimators", "lstm", "--out", "out"],
                              "ss2d rcg compare-beliefs with a learned estimator needs torch", "torch"),
    "view/torch": (["torch"], ["view", "evaluate", "--policy", "narrow,learned", "--episodes", "1", "--cycles", "10"],
                   "ss2d view evaluate with a learned policy needs torch", "torch"),
    "goals/safetensors": (["safetensors"], ["view", "goals", "--policy", "true_state,learned_team", "--games", "1",
                                            "--cycles", "10"],
                          "ss2d view goals with a learned policy needs safetensors", "torch"),
    "policy file/torch": (["torch"], ["view", "evaluate", "--policy", "my_run/best_model.safetensors",
                                      "--episodes", "1", "--cycles", "10"],
                          "ss2d view evaluate with a learned policy needs torch", "torch"),
    "view --out/matplotlib": (["matplotlib"], ["view", "evaluate", "--policy", "narrow", "--episodes", "1",
                                               "--cycles", "10", "--out", "out"],
                              "ss2d view evaluate --out needs matplotlib", "render"),
    "generate/ray": (["ray"], ["generate", "--games", "1", "--cycles", "20", "--backend", "ray", "--out", "out"],
                     "ss2d generate --backend ray needs ray", "ray"),
}


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_missing_extra_is_one_line_before_any_work(case, tmp_path):
    blocked, argv, need, extra = CASES[case]
    (tmp_path / "data").mkdir()
    res = ss2d_without(blocked, *argv, cwd=tmp_path)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2, res.stderr[-2000:]
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr[-2000:]
    assert lines[0].startswith(f"ss2d: error: {need}: pip install 'ss2d-vision[{extra}]'"), lines[0]
    assert not (tmp_path / "out").exists(), "work was done before the check"


def test_the_same_commands_run_when_nothing_is_blocked(tmp_path):
    res = ss2d_without([], "view", "evaluate", "--policy", "narrow", "--episodes", "1", "--cycles", "10",
                       cwd=tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]


def test_require_names_the_extra_and_cpu_torch(monkeypatch):
    monkeypatch.setitem(sys.modules, "torch", None)
    with pytest.raises(MissingExtra, match=r"^x needs torch: pip install 'ss2d-vision\[torch\]' \(CPU torch"):
        require("torch", what="x")
    with pytest.raises(MissingExtra, match=r"^no_such_pkg_ss2d is not installed: pip install 'ss2d-vision\[ray\]'$"):
        require("no_such_pkg_ss2d", "ray")


def test_require_keeps_the_real_error_of_a_broken_package(tmp_path, monkeypatch):
    (tmp_path / "brokenpkg_ss2d.py").write_text("import missing_dependency_ss2d\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ModuleNotFoundError) as exc:
        require("brokenpkg_ss2d", "render")
    assert not isinstance(exc.value, MissingExtra) and exc.value.name == "missing_dependency_ss2d"


def _extras():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    return {extra: {req.split(">")[0].split("=")[0].split("[")[0].strip().lower() for req in reqs}
            for extra, reqs in meta.items()}


def test_each_module_is_in_the_extra_its_error_names():
    extras = _extras()
    for module, extra in EXTRA_OF.items():
        assert DIST.get(module, module) in extras[extra], (module, extra)


@pytest.mark.parametrize("extra, modules", [
    ("render", ["matplotlib"]), ("torch", ["torch", "safetensors"]),
    ("study", ["torch", "safetensors", "matplotlib"]),
    ("rl", ["stable_baselines3", "torch", "safetensors", "matplotlib", "rich", "tqdm"]),
    ("experiments", ["tyro", "stable_baselines3", "torch", "safetensors", "matplotlib"]),
    ("ray", ["ray"]),
    ("dev", ["pytest", "hypothesis", "ruff", "mutmut", "tyro", "matplotlib", "stable_baselines3", "torch",
             "safetensors"])])
def test_extras_hold_what_their_commands_need(extra, modules):
    assert {DIST.get(m, m) for m in modules} <= _extras()[extra]


def test_the_wheel_ships_every_data_file():
    """Each file below a package's data/ folder matches a package-data glob (else a pip install lacks it)."""
    import fnmatch

    globs = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    data_files = [p for p in (ROOT / "ss2d_env").rglob("data/*") if p.is_file() and "__pycache__" not in p.parts]
    assert data_files
    for path in data_files:
        package = ".".join(path.parent.parent.relative_to(ROOT).parts)
        rel = path.relative_to(path.parent.parent).as_posix()
        assert any(fnmatch.fnmatch(rel, g) for g in globs.get(package, [])), f"{path} is not in package-data"
