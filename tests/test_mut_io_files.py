"""Mutation-driven tests of the file helpers: atomic writes, the folder lock, the output-path checks.

Every expected value follows from the module's documented rule (temp file named
``.tmp-<random>-<target>`` beside the target, permissions ``0o666 & ~umask``, the lock file holding
``<pid>\\n`` while held and nothing after, one-line ``ValueError`` naming the path), not from a run
of the code under test. Faults are injected with monkeypatch (a racing unlink, a write that raises).
"""

from __future__ import annotations

import fcntl
import os
import stat
import sys
from pathlib import Path

import pytest

from ss2d_env.io import atomic, lock, paths
from ss2d_env.io.atomic import TMP_PREFIX, atomic_write, atomic_write_bytes, atomic_write_text, clean_temp_files
from ss2d_env.io.lock import LOCK_NAME, FolderLockedError, folder_lock
from ss2d_env.io.paths import check_not_input, check_output_dir, check_output_file


@pytest.fixture
def umask_022():
    """Run the test under umask 0o022 (restored after)."""
    old = os.umask(0o022)
    yield 0o022
    os.umask(old)


# ---------------------------------------------------------------------------------------- atomic
def test_temp_file_is_beside_the_target_and_named_by_the_rule(tmp_path):
    target = tmp_path / "sub" / "result.csv"
    names = []

    def write(fh):
        names.extend(os.listdir(target.parent))  # the temp file exists while we write
        fh.write(b"abc")

    atomic_write(target, write)
    assert len(names) == 1  # in the target's folder: the rename is atomic on one file system
    name = names[0]
    assert name.startswith(".tmp-") and name.endswith("-result.csv")
    middle = name[len(".tmp-"):-len("-result.csv")]
    assert len(middle) >= 6 and middle.replace("_", "").isalnum()  # mkstemp's random letters only
    assert os.listdir(target.parent) == ["result.csv"] and target.read_bytes() == b"abc"
    assert TMP_PREFIX == ".tmp-"


def test_relative_target_is_written_in_the_current_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    atomic_write_text("plain.txt", "héllo")
    assert (tmp_path / "plain.txt").read_bytes() == b"h\xc3\xa9llo"
    assert os.listdir(tmp_path) == ["plain.txt"]


@pytest.mark.parametrize("umask_value, mode", [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600), (0, 0o666)])
def test_written_file_mode_is_0666_less_the_umask(tmp_path, umask_value, mode):
    old = os.umask(umask_value)
    try:
        atomic_write_bytes(tmp_path / "f.bin", b"x")
        assert os.umask(old) == umask_value  # the umask is restored
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "f.bin").stat().st_mode) == mode


def test_replacing_an_existing_file_keeps_only_the_new_bytes(tmp_path):
    target = tmp_path / "f.bin"
    target.write_bytes(b"a much longer old content")
    atomic_write_bytes(target, b"new")
    assert target.read_bytes() == b"new"
    assert os.listdir(tmp_path) == ["f.bin"]


def test_keyboard_interrupt_in_the_writer_removes_the_temp_file(tmp_path):
    def write(fh):
        fh.write(b"half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(tmp_path / "x.bin", write)
    assert os.listdir(tmp_path) == []


def test_writer_that_removed_its_temp_file_still_raises_its_own_error(tmp_path):
    def write(fh):
        os.unlink(tmp_path / os.listdir(tmp_path)[0])  # the temp file is gone when the cleanup runs
        raise RuntimeError("writer failed")

    with pytest.raises(RuntimeError, match="writer failed"):
        atomic_write(tmp_path / "x.bin", write)


def _litter(folder: Path) -> None:
    """Two stale temp files, a user file, a temp-named folder and a temp-named link to a user file."""
    (folder / ".tmp-abc-game_00001.npz").write_bytes(b"1")
    (folder / ".tmp-xyz-game_00001.json").write_bytes(b"2")
    (folder / "keep.txt").write_text("user")
    (folder / ".tmp-dir").mkdir()
    (folder / ".tmp-link").symlink_to(folder / "keep.txt")
    (folder / "tmp-not-hidden").write_text("user")


def test_clean_temp_files_removes_only_regular_temp_files(tmp_path, monkeypatch):
    folder = tmp_path / "out"
    folder.mkdir()
    _litter(folder)
    monkeypatch.chdir(tmp_path)  # the folder is not the current one
    removed = clean_temp_files(folder)
    assert removed == [".tmp-abc-game_00001.npz", ".tmp-xyz-game_00001.json"]
    assert sorted(os.listdir(folder)) == [".tmp-dir", ".tmp-link", "keep.txt", "tmp-not-hidden"]
    assert (folder / ".tmp-link").is_symlink() and (folder / "keep.txt").read_text() == "user"
    assert clean_temp_files(folder) == []


def test_clean_temp_files_goes_on_after_a_file_removed_by_another_process(tmp_path, monkeypatch):
    for i in range(4):
        (tmp_path / f".tmp-{i}-f").write_bytes(b"x")
    real = os.unlink
    raced = []

    def racing_unlink(p, *a, **k):
        if not raced:  # the first file vanishes just before our unlink (another cleaner won)
            real(p)
            raced.append(os.path.basename(p))
            raise FileNotFoundError(p)
        return real(p, *a, **k)

    monkeypatch.setattr(atomic.os, "unlink", racing_unlink)
    removed = clean_temp_files(tmp_path)
    assert os.listdir(tmp_path) == []
    assert removed == sorted({f".tmp-{i}-f" for i in range(4)} - set(raced))


# ---------------------------------------------------------------------------------------- lock
def test_lock_creates_the_folder_and_writes_the_pid_then_empties_the_file(tmp_path, umask_022):
    folder = tmp_path / "a" / "b"
    with folder_lock(str(folder)) as got:
        assert got == folder and isinstance(got, Path)
        assert LOCK_NAME == ".lock"
        assert (folder / ".lock").read_text() == f"{os.getpid()}\n"
        assert stat.S_IMODE((folder / ".lock").stat().st_mode) == 0o644
    assert (folder / ".lock").exists() and (folder / ".lock").read_bytes() == b""  # kept, emptied


def test_second_holder_is_refused_with_folder_pid_and_lock_file(tmp_path):
    with folder_lock(tmp_path):
        with pytest.raises(FolderLockedError) as info:
            with folder_lock(tmp_path):
                pytest.fail("the body ran under a held lock")
        msg = str(info.value)
        assert isinstance(info.value, ValueError) and "\n" not in msg
        assert msg.startswith(f"{tmp_path} is in use by another run (pid {os.getpid()}, lock file ")
        assert str(tmp_path / ".lock") in msg
        assert (tmp_path / ".lock").read_text() == f"{os.getpid()}\n"  # the refusal did not touch it
    with folder_lock(tmp_path):  # released: a new holder gets it
        pass


def test_refusal_names_an_unknown_owner_when_the_lock_file_is_empty(tmp_path):
    fd = os.open(tmp_path / ".lock", os.O_RDWR | os.O_CREAT)
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)  # even a shared lock held elsewhere blocks us
        with pytest.raises(FolderLockedError, match=r"\(pid unknown, lock file "):
            with folder_lock(tmp_path):
                pass
    finally:
        os.close(fd)


def test_refusal_reads_a_long_stale_pid_line(tmp_path):
    (tmp_path / ".lock").write_text("  4194304\n")
    fd = os.open(tmp_path / ".lock", os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        with pytest.raises(FolderLockedError, match=r"\(pid 4194304, "):
            with folder_lock(tmp_path):
                pass
    finally:
        os.close(fd)


def test_lock_is_released_when_the_block_raises(tmp_path):
    with pytest.raises(RuntimeError):
        with folder_lock(tmp_path):
            raise RuntimeError("boom")
    fd = os.open(tmp_path / ".lock", os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # would raise BlockingIOError if still held
    finally:
        os.close(fd)


def test_a_stale_pid_is_replaced_not_appended(tmp_path):
    (tmp_path / ".lock").write_text("123456789\n")
    with folder_lock(tmp_path):
        assert (tmp_path / ".lock").read_text() == f"{os.getpid()}\n"


def test_try_lock_is_exclusive_and_non_blocking(tmp_path):
    p = tmp_path / "f"
    a, b = os.open(p, os.O_RDWR | os.O_CREAT), os.open(p, os.O_RDWR)
    try:
        assert lock._try_lock(a) is True
        assert lock._try_lock(b) is False  # returns at once instead of waiting
        fcntl.flock(a, fcntl.LOCK_UN)
        assert lock._try_lock(b) is True
    finally:
        os.close(a)
        os.close(b)


class _FakeMsvcrt:
    """Windows' ``msvcrt`` as far as ``_try_lock`` uses it: ``locking(fd, mode, nbytes)``."""

    LK_NBLCK = 2  # the value of Windows' _LK_NBLCK

    def __init__(self, held: bool):
        self.held, self.calls = held, []

    def locking(self, *args):
        self.calls.append(args)
        if self.held:
            raise OSError(36, "Resource deadlock avoided")  # what msvcrt raises after its retries


@pytest.mark.parametrize("held", [False, True])
def test_try_lock_on_windows_locks_one_byte_without_waiting(monkeypatch, held):
    fake = _FakeMsvcrt(held)
    monkeypatch.setitem(sys.modules, "fcntl", None)  # import fcntl raises ImportError, as on Windows
    monkeypatch.setitem(sys.modules, "msvcrt", fake)
    assert lock._try_lock(7) is (not held)
    assert fake.calls == [(7, _FakeMsvcrt.LK_NBLCK, 1)]


# ---------------------------------------------------------------------------------------- paths
def _deny_write(monkeypatch, denied: Path) -> None:
    """Make ``os.access`` in paths.py refuse write access to ``denied`` (root can write anywhere)."""
    real = os.access

    def access(p, mode, *a, **k):
        if Path(p) == denied and mode & os.W_OK:
            return False
        return real(p, mode, *a, **k)

    monkeypatch.setattr(paths.os, "access", access)


def test_output_that_is_the_input_through_a_path_a_link_or_a_hard_link(tmp_path):
    src = tmp_path / "in.rcg"
    src.write_text("x")
    (tmp_path / "soft.rcg").symlink_to(src)
    os.link(src, tmp_path / "hard.rcg")
    (tmp_path / "sub").mkdir()
    for out in (src, tmp_path / "sub" / ".." / "in.rcg", tmp_path / "soft.rcg", tmp_path / "hard.rcg"):
        with pytest.raises(ValueError, match=r"^output .* is the input .*in\.rcg; choose another output path$"):
            check_not_input(out, [tmp_path / "other.rcg", src])  # the second input matches
        with pytest.raises(ValueError, match="is the input"):
            check_output_file(out, [src])
    check_not_input(tmp_path / "new.rcg", [src, tmp_path / "missing.rcg"])  # nothing raised
    assert check_output_file(tmp_path / "new.rcg", [src]) == tmp_path / "new.rcg"


def test_not_yet_existing_output_equal_to_a_not_yet_existing_input_is_refused(tmp_path):
    with pytest.raises(ValueError, match="is the input"):
        check_not_input(tmp_path / "a" / ".." / "x.csv", [tmp_path / "x.csv"])


def test_same_is_false_when_the_file_system_fails(tmp_path, monkeypatch):
    a, b = tmp_path / "a", tmp_path / "b"
    a.write_text("1")
    b.write_text("2")
    assert paths._same(a, a) is True and paths._same(a, b) is False
    assert paths._same(a, tmp_path / "missing") is False

    def broken(x, y):
        raise PermissionError(x)

    monkeypatch.setattr(paths.os.path, "samefile", broken)
    assert paths._same(a, a) is False


def test_output_file_checks(tmp_path, monkeypatch):
    out = check_output_file(str(tmp_path / "a" / "b" / "f.csv"))
    assert out == tmp_path / "a" / "b" / "f.csv" and isinstance(out, Path)
    assert not (tmp_path / "a").exists()  # checking creates nothing
    with pytest.raises(ValueError, match=r"^output .* is a folder; give a file name$"):
        check_output_file(tmp_path)
    (tmp_path / "plain").write_text("x")
    assert check_output_file(tmp_path / "plain") == tmp_path / "plain"  # an existing writable file is fine
    with pytest.raises(ValueError, match=r"^cannot write .*plain.x/y\.csv: .*plain is not a folder$"):
        check_output_file(tmp_path / "plain" / "x" / "y.csv")
    _deny_write(monkeypatch, tmp_path / "plain")
    with pytest.raises(ValueError, match=r"^cannot write .*plain: the file is read-only$"):
        check_output_file(tmp_path / "plain")


def test_output_file_in_a_read_only_folder(tmp_path, monkeypatch):
    ro = tmp_path / "ro"
    ro.mkdir()
    _deny_write(monkeypatch, ro)
    with pytest.raises(ValueError, match=r"^cannot write .*ro.new.*f\.csv: .*ro is not writable$"):
        check_output_file(ro / "new" / "f.csv")  # the first existing parent decides
    assert check_output_file(tmp_path / "ok.csv") == tmp_path / "ok.csv"


def test_writable_parent_is_the_first_existing_folder_of_the_resolved_path(tmp_path, monkeypatch):
    assert paths._writable_parent(tmp_path / "a" / "b" / "c.txt") == tmp_path
    real = tmp_path / "real"
    real.mkdir()
    (tmp_path / "link.txt").symlink_to(real / "f.txt")
    assert paths._writable_parent(tmp_path / "link.txt") == real  # the link's target folder
    _deny_write(monkeypatch, real)
    with pytest.raises(ValueError, match="real is not writable"):
        check_output_file(tmp_path / "link.txt")


def test_output_dir_checks(tmp_path, monkeypatch):
    src = tmp_path / "game"
    src.mkdir()
    (tmp_path / "alias").symlink_to(src)
    out = check_output_dir(str(tmp_path / "new" / "out"), [src])
    assert out == tmp_path / "new" / "out" and isinstance(out, Path)
    assert not (tmp_path / "new").exists()
    for bad in (src, tmp_path / "alias", tmp_path / "x" / ".." / "game"):
        with pytest.raises(ValueError, match=r"^output folder .* is the input .*game; choose another output folder$"):
            check_output_dir(bad, [tmp_path / "other", src])
    (tmp_path / "f").write_text("x")
    with pytest.raises(ValueError, match=r"^output .*f is an existing file, not a folder$"):
        check_output_dir(tmp_path / "f")
    with pytest.raises(ValueError, match=r"^cannot write .*f.sub: .*f is not a folder$"):
        check_output_dir(tmp_path / "f" / "sub")
    assert check_output_dir(src) == src  # an existing, writable folder is fine without inputs
    _deny_write(monkeypatch, src)
    with pytest.raises(ValueError, match=r"^cannot write into .*game: the folder is not writable$"):
        check_output_dir(src)
    with pytest.raises(ValueError, match=r"^cannot write .*game.sub: .*game is not writable$"):
        check_output_dir(src / "sub")
