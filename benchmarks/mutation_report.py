"""Mutation score per module: run mutmut 3 one module at a time, print killed / applicable.

    python benchmarks/mutation_report.py run [--stage before|after] [--modules commands,helios]
    python benchmarks/mutation_report.py report [--stage before|after]

Each module runs in its own scratch copy ``out/mutation/<stage>/<module>/`` (the package, the tests
and a pyproject whose ``[tool.mutmut]`` is the project's plus ``only_mutate`` = that module and the
test subset of :data:`MODULES`), so the shared working tree is never touched and a module's run
can be stopped (``--minutes``) without losing the others. The copy is the committed tree
(``git archive HEAD``): a shared working tree in mid-edit would fail the clean run.
``before`` = the suite's own tests that exercise the module; ``after`` = those plus the
known-answer / planted-bug files. mutmut runs under ``nice -n 19`` with ``--workers`` (default 1)
children: the machine is shared.

Score = killed / applicable, applicable = every mutant that was checked (killed, timeout,
survived, no tests); mutants a stopped run never checked are counted apart ("unchecked").
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import tomllib

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "out" / "mutation"
NEW = ["tests/test_known_answers.py", "tests/test_planted_bugs.py"]  # + tests/test_mut_*.py (found at run time)

_MATCH = ["tests/test_match.py"]
_SENSOR = ["tests/test_sensor_props.py", "tests/test_kernels.py", "tests/test_sensor_fidelity.py"]
_EST = ["tests/test_estimators.py", "tests/test_plugins.py"]
_IO = ["tests/test_episodes.py", "tests/test_faults_generate.py", "tests/test_rcg_fuzz.py",
       "tests/test_faults_inputs.py"]
_RCG = ["tests/test_rcg_write.py", "tests/test_rcg_fuzz.py", "tests/test_rcg.py"]
_BENCH = ["tests/test_estimators.py", "tests/test_faults_inputs.py"]

# module -> (file to mutate, the existing tests that exercise it). The "after" stage adds NEW.
MODULES = {
    # core: rules and physics
    "commands": ("ss2d_env/core/commands.py", _MATCH),
    "fastmath": ("ss2d_env/core/fastmath.py", _MATCH + ["tests/test_kernels.py"]),
    "referee": ("ss2d_env/core/referee.py", _MATCH),
    "field": ("ss2d_env/core/field.py", _MATCH + ["tests/test_kernels.py"]),
    "params": ("ss2d_env/core/params.py", ["tests/test_params.py", "tests/test_rcg_write.py",
                                           "tests/test_new_user.py"]),
    "player_types": ("ss2d_env/core/player_types.py", ["tests/test_rcg_write.py"]),
    "constants": ("ss2d_env/core/constants.py", ["tests/test_cli_help.py", "tests/test_faults_inputs.py"]),
    "sense_body": ("ss2d_env/core/sense_body.py", ["tests/test_sense_body.py"]),
    "match": ("ss2d_env/core/match.py", _MATCH + ["tests/test_episodes.py", "tests/test_belief_play.py"]),
    "scripted": ("ss2d_env/core/teams/scripted.py", _MATCH),
    "stamina": ("ss2d_env/core/stamina.py", ["tests/test_stamina.py", "tests/test_check_physics.py",
                                             "tests/test_physics_kernels.py"]),
    "field_kernels": ("ss2d_env/core/field_kernels.py", ["tests/test_physics_kernels.py"]),
    "command_kernels": ("ss2d_env/core/command_kernels.py", ["tests/test_physics_kernels.py",
                                                             "tests/test_command_kernels.py",
                                                             "tests/test_glue_kernels.py"]),
    "collisions": ("ss2d_env/core/collisions.py", ["tests/test_collisions.py"]),
    "looking": ("ss2d_env/core/teams/looking.py", ["tests/test_looking.py"]),
    "randomise": ("ss2d_env/core/teams/randomise.py", ["tests/test_style_randomise.py"]),
    "fitted": ("ss2d_env/core/teams/fitted.py", ["tests/test_styles.py"]),
    # core: hearing
    "talk": ("ss2d_env/core/teams/talk.py", ["tests/test_talk.py", "tests/test_match_hearing.py"]),
    "audio": ("ss2d_env/core/audio.py", ["tests/test_audio_channel.py", "tests/test_match_hearing.py"]),
    # core: the senses and the world model
    "sensor": ("ss2d_env/core/sensor.py", _SENSOR),
    "see_message": ("ss2d_env/core/see_message.py", _SENSOR),
    "tracker": ("ss2d_env/core/tracker.py", ["tests/test_kernels.py", "tests/test_episodes.py"] + _EST),
    "localization": ("ss2d_env/core/localization.py", ["tests/test_localization.py"]),
    # real games: how much world models hear, how often players see the ball
    "hearing_stats": ("ss2d_env/realgames/hearing_stats.py", ["tests/test_hearing_stats.py"]),
    "ball_watch": ("ss2d_env/realgames/ball_watch.py", ["tests/test_ball_watch.py"]),
    # estimators
    "base": ("estimators/base.py", _EST + ["tests/test_layout.py"]),
    "last_seen": ("estimators/last_seen.py", _EST),
    "helios": ("estimators/helios.py", _EST + ["tests/test_hearing_beliefs.py"]),
    "kalman": ("estimators/kalman.py", _EST),
    "online": ("estimators/learned/online.py", ["tests/test_learned_reach.py"]),
    # io
    "atomic": ("ss2d_env/io/atomic.py", _IO),
    "lock": ("ss2d_env/io/lock.py", _IO),
    "paths": ("ss2d_env/io/paths.py", _IO),
    "episodes": ("ss2d_env/io/episodes.py", _IO),
    "rcg": ("ss2d_env/io/rcg.py", _RCG),
    # the benchmark engine
    "accuracy": ("ss2d_env/study/accuracy.py", _BENCH),
    "evaluate": ("ss2d_env/study/evaluate.py", _BENCH),
}
CAUGHT = {"killed", "timeout", "segfault", "caught by type check"}
# numba cannot compile mutmut's trampolines: these modules run their pure-Python twin under mutation
MODULE_ENV = {"collisions": {"SS2D_KERNELS": "numpy"}, "looking": {"SS2D_KERNELS": "numpy"},
              # the kernels run as plain Python (njit a no-op): mutmut's trampolines cannot be compiled
              "field_kernels": {"SS2D_KERNELS": "numpy"}, "command_kernels": {"SS2D_KERNELS": "numpy"},
              "stamina": {"SS2D_KERNELS": "numpy"}}


def _status(code) -> str:
    from mutmut.stats import status_by_exit_code

    return status_by_exit_code[code]


def _toml_list(values) -> str:
    return json.dumps([str(v) for v in values])  # a JSON list of strings is a TOML array


def _pyproject(target: str, tests: list[str]) -> str:
    """The project's pyproject with ``[tool.mutmut]`` narrowed to one module and its tests."""
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    base = tomllib.loads(text).get("tool", {}).get("mutmut", {})
    text = re.sub(r"(?ms)^\[tool\.mutmut\]\n.*?(?=^\[)", "", text)
    cfg = {**base, "only_mutate": [target], "pytest_add_cli_args_test_selection": tests}
    lines = ["[tool.mutmut]"] + [f"{k} = {_toml_list(v) if isinstance(v, list) else json.dumps(v)}"
                                 for k, v in cfg.items()]
    return text + "\n" + "\n".join(lines) + "\n"


def _scratch(stage: str, name: str) -> Path:
    target, tests = MODULES[name]
    new = NEW + sorted(str(p.relative_to(ROOT)) for p in (ROOT / "tests").glob("test_mut_*.py"))
    tests = tests + [t for t in new if t not in tests] if stage == "after" else tests
    work = OUT / stage / name
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    # the committed tree (HEAD), not the working tree: others edit files while a run goes on
    tar = subprocess.run(["git", "archive", "HEAD", "ss2d_env", "estimators", "tests"], cwd=ROOT, check=True,
                         capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(work)], input=tar, check=True)
    (work / "pyproject.toml").write_text(_pyproject(target, tests), encoding="utf-8")
    return work


def run(stage: str, names: list[str], minutes: float, workers: int) -> None:
    """Run mutmut for each module in turn, stopping a module after ``minutes``."""
    mutmut = Path(sys.executable).parent / "mutmut"
    # the slices in tests/data only: the full recordings would make every mutant's run slow
    env = dict(os.environ, SS2D_SHARED_DATA=str(OUT / "no-shared-data"), NUMBA_NUM_THREADS="1",
               OMP_NUM_THREADS="1")
    for name in names:
        work = _scratch(stage, name)
        t0 = time.perf_counter()
        with open(work / "mutmut.log", "w") as log:
            proc = subprocess.Popen(["nice", "-n", "19", str(mutmut), "run", "--max-children", str(workers)],
                                    cwd=work, env={**env, **MODULE_ENV.get(name, {})}, stdout=log,
                                    stderr=subprocess.STDOUT, start_new_session=True)
            try:
                proc.wait(timeout=minutes * 60)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGTERM)  # our own child's process group only
                proc.wait()
        print(f"{name}: {time.perf_counter() - t0:.0f} s, exit {proc.returncode}", flush=True)
    report(stage, names)


def counts(stage: str, name: str) -> dict:
    """``{status: n}`` of one module's run, from mutmut's ``.meta`` files."""
    target = MODULES[name][0]
    meta = OUT / stage / name / "mutants" / (target + ".meta")
    out: dict[str, int] = {}
    if not meta.exists():
        return out
    for code in json.loads(meta.read_text(encoding="utf-8"))["exit_code_by_key"].values():
        s = _status(code)
        out[s] = out.get(s, 0) + 1
    return out


def survivors(stage: str, name: str) -> list[str]:
    """Names of the mutants of one module that survived (``mutmut show NAME`` in its folder)."""
    meta = OUT / stage / name / "mutants" / (MODULES[name][0] + ".meta")
    if not meta.exists():
        return []
    codes = json.loads(meta.read_text(encoding="utf-8"))["exit_code_by_key"]
    return sorted(k for k, c in codes.items() if _status(c) in ("survived", "no tests"))


def report(stage: str, names: list[str]) -> None:
    """Print killed / applicable per module."""
    print(f"{'module':<12} {'file':<32} {'killed':>6} / {'applicable':<10} {'score':>6}  survived  no-tests  unchecked")
    for name in names:
        c = counts(stage, name)
        if not c:
            print(f"{name:<12} {MODULES[name][0]:<32} (no run)")
            continue
        killed = sum(n for s, n in c.items() if s in CAUGHT)
        unchecked = c.get("not checked", 0) + c.get("check was interrupted by user", 0)
        applicable = sum(c.values()) - unchecked
        score = f"{100 * killed / applicable:5.1f}%" if applicable else "  -  "
        print(f"{name:<12} {MODULES[name][0]:<32} {killed:>6} / {applicable:<10} {score:>6}  "
              f"{c.get('survived', 0):>8}  {c.get('no tests', 0):>8}  {unchecked:>9}")


def main(argv=None) -> None:
    """Command line: ``run`` or ``report``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("action", choices=("run", "report", "survivors"))
    ap.add_argument("--stage", choices=("before", "after"), default="after")
    ap.add_argument("--modules", default=",".join(MODULES), help="comma-separated names of MODULES")
    ap.add_argument("--minutes", type=float, default=10.0, help="stop a module's run after this long")
    ap.add_argument("--workers", type=int, default=1, help="mutmut --max-children (1-2 on a shared machine)")
    args = ap.parse_args(argv)
    names = [n for n in args.modules.split(",") if n]
    unknown = [n for n in names if n not in MODULES]
    if unknown:
        raise SystemExit(f"unknown module(s) {unknown}; known {sorted(MODULES)}")
    if args.action == "run":
        run(args.stage, names, args.minutes, args.workers)
    elif args.action == "report":
        report(args.stage, names)
    else:
        for n in names:
            print(n, *survivors(args.stage, n), sep="\n  ")


if __name__ == "__main__":
    main()
