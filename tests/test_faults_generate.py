"""``ss2d generate`` under faults: kill -9 and resume, Ctrl-C with workers, concurrent runs, wrong resumes,
damaged games, stale temp files, bad arguments. Games are short (60-300 cycles) so that each test takes seconds.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ss2d_env.io.episodes import read_episode
from ss2d_env.io.lock import FolderLockedError, folder_lock
from ss2d_env.study.generate import generate, generate_from_rcg

ROOT = Path(__file__).resolve().parents[1]


def _popen(out: Path, *args: str) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "ss2d_env", "generate", "--out", str(out), *args]
    # SIGINT back to its default in the child: a test run started in the background of a
    # non-interactive shell inherits SIGINT ignored, and Python then installs no Ctrl-C handler
    return subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=_default_sigint)


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _run(out: Path, *args: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "ss2d_env", "generate", "--out", str(out), *args]
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)


def _wait(cond, timeout: float = 60.0) -> None:
    t0 = time.monotonic()
    while not cond():
        if time.monotonic() - t0 > timeout:
            raise AssertionError("timed out waiting")
        time.sleep(0.01)


def _sidecars(out: Path) -> int:
    return len(list(out.glob("game_*.json")))


def _descendants(pid: int) -> list[int]:
    """All processes below ``pid`` (read from /proc before it dies: orphans are re-parented)."""
    found, todo = [], [pid]
    while todo:
        p = todo.pop()
        try:
            kids = [int(k) for k in Path(f"/proc/{p}/task/{p}/children").read_text().split()]
        except OSError:
            continue
        found += kids
        todo += kids
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")  # a zombie has exited; only its parent's reaping is left


def _files(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(out.glob("game_*"))}


linux_only = pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="reads /proc (Linux)")


def test_kill9_then_resume_is_complete_and_identical(tmp_path):
    ref, out = tmp_path / "ref", tmp_path / "out"
    generate(8, ref, cycles=120, seed=3, workers=1, progress=False)
    proc = _popen(out, "--games", "8", "--cycles", "120", "--seed", "3", "--workers", "1")
    _wait(lambda: _sidecars(out) >= 3)
    proc.kill()
    proc.communicate(timeout=30)
    assert json.loads((out / "dataset.json").read_text())["status"] == "incomplete"
    assert 3 <= _sidecars(out) < 8
    res = _run(out, "--games", "8", "--cycles", "120", "--seed", "3", "--workers", "2")
    assert res.returncode == 0, res.stderr
    assert _files(out) == _files(ref)  # npz and sidecars byte for byte
    assert not list(out.glob(".tmp-*"))
    assert json.loads((out / "dataset.json").read_text())["status"] == "complete"


@linux_only
def test_kill9_of_the_parent_kills_its_workers(tmp_path):
    out = tmp_path / "out"
    proc = _popen(out, "--games", "40", "--cycles", "300", "--workers", "2")
    # a game written = the workers are past their start-up (where they arm the parent-death signal)
    _wait(lambda: _sidecars(out) >= 1 and len(_descendants(proc.pid)) >= 2)
    workers = _descendants(proc.pid)
    proc.kill()
    proc.communicate(timeout=60)  # returns once no worker holds the pipes any more
    _wait(lambda: not any(_alive(w) for w in workers), timeout=15.0)
    with folder_lock(out):  # the dead run's lock does not block
        pass


@linux_only
def test_sigint_with_two_workers_stops_promptly(tmp_path):
    out = tmp_path / "out"
    proc = _popen(out, "--games", "40", "--cycles", "300", "--workers", "2")
    _wait(lambda: _sidecars(out) >= 1 and len(_descendants(proc.pid)) >= 2)
    workers = _descendants(proc.pid)
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)  # as Ctrl-C does: the whole process group
    _, err = proc.communicate(timeout=60)
    # promptly = it did not play the remaining games (checked below: fewer than 40 kept); the time
    # bound is only a loose guard, a loaded machine may take seconds to tear the pool down
    assert time.monotonic() - t0 < 30.0
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if "ss2d generate: interrupted" in ln]
    assert len(lines) == 1 and "of 40 games complete" in lines[0] and "run the same command again" in lines[0]
    _wait(lambda: not any(_alive(w) for w in workers), timeout=3.0)
    kept = sorted(out.glob("game_*.json"))
    assert 1 <= len(kept) < 40
    for side in kept:
        read_episode(side.with_suffix(".npz"))  # every kept game is complete


@linux_only
def test_sigint_does_not_wait_for_the_running_games(tmp_path):
    out = tmp_path / "out"
    proc = _popen(out, "--games", "4", "--workers", "2")  # full games: several seconds each
    _wait(lambda: len(_descendants(proc.pid)) >= 2)
    time.sleep(0.5)
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    # had it waited for the two running games, they would be complete and written
    assert proc.returncode == 130 and "0 of 4 games complete" in err, err
    assert _sidecars(out) == 0
    assert time.monotonic() - t0 < 30.0  # loose guard only (a full game takes seconds)


def test_a_second_concurrent_run_is_refused(tmp_path):
    out = tmp_path / "out"
    # long enough that the first run still holds the folder while the second starts (killed below)
    first = _popen(out, "--games", "40", "--cycles", "3000", "--workers", "1")
    try:
        _wait(lambda: (out / "dataset.json").exists())
        second = _run(out, "--games", "40", "--cycles", "3000", "--workers", "1")
        assert second.returncode == 2
        err = second.stderr.strip().splitlines()
        assert len(err) == 1 and str(out) in err[0] and f"pid {first.pid}" in err[0]
    finally:
        first.kill()
        first.communicate(timeout=30)


def test_held_lock_refuses_in_process_and_leaves_temp_files(tmp_path):
    stale = tmp_path / ".tmp-abc-game_00000.npz"
    tmp_path.mkdir(exist_ok=True)
    stale.write_bytes(b"half")
    with folder_lock(tmp_path):
        with pytest.raises(FolderLockedError, match=f"pid {os.getpid()}"):
            generate(1, tmp_path, cycles=20, workers=1, progress=False)
    assert stale.exists()  # not ours to clean while another run holds the folder


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("small")
    generate(3, out, cycles=60, seed=7, workers=1, progress=False)
    return out, _files(out), (out / "dataset.json").read_bytes()


@pytest.mark.parametrize("change, field", [({"seed": 8}, "seed"), ({"cycles": 61}, "cycles"),
                                           ({"teams": ("possession", "counter")}, "teams")])
def test_resume_with_other_arguments_is_refused(small_run, change, field):
    out, files, dataset = small_run
    args = {"cycles": 60, "seed": 7, "workers": 1, "progress": False, **change}
    with pytest.raises(ValueError, match=f"different {field}"):
        generate(3, out, **args)
    assert _files(out) == files and (out / "dataset.json").read_bytes() == dataset  # nothing touched


def test_resume_with_another_seed_through_the_cli(small_run):
    out, files, _ = small_run
    res = _run(out, "--games", "3", "--cycles", "60", "--seed", "9")
    assert res.returncode == 2 and "different seed: 7 there, 9 in this run" in res.stderr
    assert _files(out) == files


def test_foreign_folders_are_refused(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "game_00000.npz").write_bytes(b"someone else's")
    with pytest.raises(ValueError, match="no dataset.json"):
        generate(1, tmp_path / "a", cycles=20, workers=1, progress=False)
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "dataset.json").write_text(json.dumps({"kind": "ss2d generate --from-rcg", "episodes": 1}))
    with pytest.raises(ValueError, match="kind 'ss2d generate --from-rcg'"):
        generate(1, tmp_path / "b", cycles=20, workers=1, progress=False)
    (tmp_path / "b" / "dataset.json").write_text("null")
    with pytest.raises(ValueError, match="corrupt dataset.json"):
        generate(1, tmp_path / "b", cycles=20, workers=1, progress=False)


def test_damaged_games_are_regenerated_and_reported(tmp_path, capsys):
    generate(4, tmp_path, cycles=60, seed=2, workers=1, progress=False)
    good = _files(tmp_path)
    g0, g1, g2 = (tmp_path / f"game_0000{i}.npz" for i in range(3))
    g0.write_bytes(good[g0.name][: len(good[g0.name]) // 2])  # truncated npz beside its sidecar
    g1.write_bytes(good[g2.name])  # a torn pair: another game's npz beside this sidecar
    g2.with_suffix(".json").write_text("null")
    res = generate(4, tmp_path, cycles=60, seed=2, workers=1, progress=True)
    err = capsys.readouterr().err
    assert res["generated"] == 3 and res["skipped_existing"] == 1
    assert set(res["regenerated"]) == {"0", "1", "2"}
    assert "corrupt or truncated" in res["regenerated"]["0"] and "torn pair" in res["regenerated"]["1"]
    for i in range(3):
        assert f"regenerating game {i}:" in err
    assert _files(tmp_path) == good


def test_a_game_of_another_run_is_regenerated(tmp_path):
    generate(2, tmp_path / "a", cycles=60, seed=2, workers=1, progress=False)
    generate(2, tmp_path / "b", cycles=60, seed=5, workers=1, progress=False)
    good = _files(tmp_path / "a")
    for suffix in (".npz", ".json"):  # a complete, valid game of the seed-5 run slipped into the seed-2 folder
        name = "game_00001" + suffix
        (tmp_path / "a" / name).write_bytes((tmp_path / "b" / name).read_bytes())
    res = generate(2, tmp_path / "a", cycles=60, seed=2, workers=1, progress=False)
    assert list(res["regenerated"]) == ["1"] and "seed" in res["regenerated"]["1"]
    assert _files(tmp_path / "a") == good


def test_stale_temp_files_are_cleaned(tmp_path):
    names = [".tmp-k2j3-game_00000.npz", ".tmp-x9-dataset.json"]
    for n in names:
        (tmp_path / n).write_bytes(b"left by a killed run")
    (tmp_path / "notes.tmp-").write_text("mine")
    res = generate(1, tmp_path, cycles=20, workers=1, progress=False)
    assert res["cleaned_tmp"] == 2
    assert not list(tmp_path.glob(".tmp-*")) and (tmp_path / "notes.tmp-").read_text() == "mine"


@pytest.mark.parametrize("kwargs, name", [
    ({"games": 0}, "games"), ({"games": -3}, "games"), ({"games": 2.5}, "games"),
    ({"workers": 0}, "workers"), ({"workers": -1}, "workers"),
    ({"cycles": 0}, "cycles"), ({"cycles": -10}, "cycles"),
    ({"seed": "zero"}, "seed"), ({"backend": "dask"}, "backend"),
])
def test_bad_generate_values_name_the_argument(tmp_path, kwargs, name):
    args = {"games": 1, "cycles": 20, "workers": 1, "progress": False, **kwargs}
    with pytest.raises(ValueError, match=rf"^{name} must"):
        generate(args.pop("games"), tmp_path / "out", **args)
    assert not (tmp_path / "out").exists()  # refused before anything is written


def test_unknown_team_style_lists_the_known_ones(tmp_path):
    with pytest.raises(ValueError, match=r"unknown team style 'tikitaka'; known: \[.*'possession'.*'pressing'"):
        generate(1, tmp_path, teams=("possession", "tikitaka"), cycles=20, workers=1, progress=False)


@pytest.mark.parametrize("kwargs, name", [({"parts": 0}, "parts"), ({"parts": -2}, "parts"),
                                          ({"halves": 2}, "halves"), ({"halves": -1}, "halves")])
def test_bad_from_rcg_values_name_the_argument(tmp_path, kwargs, name):
    with pytest.raises(ValueError, match=rf"^{name} must"):
        generate_from_rcg(tmp_path, tmp_path / "out", **kwargs)


def test_bad_workers_through_the_cli(tmp_path):
    res = _run(tmp_path, "--games", "1", "--cycles", "20", "--workers", "0")
    assert res.returncode == 2 and "workers" in res.stderr and "Traceback" not in res.stderr


def test_from_rcg_refuses_a_folder_of_simulated_games_and_is_locked(tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    (logs / "g.rcg.gz").write_bytes((ROOT / "tests" / "data" / "game1_first200.rcg.gz").read_bytes())
    generate(1, tmp_path / "sim", cycles=20, workers=1, progress=False)
    before = _files(tmp_path / "sim")
    with pytest.raises(ValueError, match="simulated games"):
        generate_from_rcg(logs, tmp_path / "sim")
    assert _files(tmp_path / "sim") == before
    with folder_lock(tmp_path / "real"), pytest.raises(FolderLockedError, match="in use by another run"):
        generate_from_rcg(logs, tmp_path / "real")
    res = generate_from_rcg(logs, tmp_path / "real", parts=2)
    assert res["episodes"] == 2 and json.loads((tmp_path / "real" / "dataset.json").read_text())["parts"] == 2
    with pytest.raises(ValueError, match="kind 'ss2d generate --from-rcg'"):  # and the other way round
        generate(1, tmp_path / "real", cycles=20, workers=1, progress=False)


def test_communication_is_part_of_the_run_and_of_the_games(tmp_path):
    from ss2d_env.io.episodes import read_episode

    on, off = tmp_path / "on", tmp_path / "off"
    generate(1, on, cycles=30, seed=4, workers=1, progress=False)
    generate(1, off, cycles=30, seed=4, workers=1, progress=False, communication=False)
    a, b = read_episode(on / "game_00000.npz"), read_episode(off / "game_00000.npz")
    assert a.meta["communication"] is True and b.meta["communication"] is False
    assert "heard_speaker" in a.arrays and "heard_speaker" not in b.arrays
    np.testing.assert_array_equal(a.arrays["pos"], b.arrays["pos"])  # the same game: hearing changes beliefs only
    with pytest.raises(ValueError, match="communication"):
        generate(1, on, cycles=30, seed=4, workers=1, progress=False, communication=False)
    with pytest.raises(ValueError, match="communication must be True or False"):
        generate(1, tmp_path / "x", cycles=30, seed=4, workers=1, progress=False, communication="yes")
