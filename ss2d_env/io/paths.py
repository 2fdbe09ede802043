"""Output-path checks shared by every command: say what is wrong before any work is done.

An output that is also an input would destroy the input; an output folder that is a file, or
a place that cannot be written, would fail only after a long run. Both are refused up front
with a one-line ``ValueError`` naming the path.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

__all__ = ["check_not_input", "check_output_file", "check_output_dir"]


def _same(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def check_not_input(out: str | os.PathLike[str], inputs: Iterable[str | os.PathLike[str]]) -> None:
    """Raise if ``out`` is one of ``inputs`` (the same file through any path or link)."""
    o = Path(out)
    for i in inputs:
        ip = Path(i)
        if _same(o, ip) or o.resolve() == ip.resolve():
            raise ValueError(f"output {o} is the input {ip}; choose another output path")


def _writable_parent(path: Path) -> Path:
    parent = path.resolve().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise ValueError(f"cannot write {path}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write {path}: {parent} is not writable")
    return parent


def check_output_file(out: str | os.PathLike[str], inputs: Iterable[str | os.PathLike[str]] = ()) -> Path:
    """An output file path that can be written and is none of ``inputs``; returns it as a Path.

    An existing file inside an input folder counts as an input (the command may read it): refused.
    """
    o = Path(out)
    if o.is_dir():
        raise ValueError(f"output {o} is a folder; give a file name")
    inputs = list(inputs)
    check_not_input(o, inputs)
    if o.exists():
        for i in inputs:
            ip = Path(i)
            if ip.is_dir() and ip.resolve() in o.resolve().parents:
                raise ValueError(f"output {o} is an existing file inside the input folder {ip}; choose another "
                                 "output path")
    _writable_parent(o)
    if o.exists() and not os.access(o, os.W_OK):
        raise ValueError(f"cannot write {o}: the file is read-only")
    return o


def check_output_dir(out: str | os.PathLike[str], inputs: Iterable[str | os.PathLike[str]] = ()) -> Path:
    """An output folder that exists or can be made and is none of ``inputs``; returns it."""
    o = Path(out)
    if o.exists() and not o.is_dir():
        raise ValueError(f"output {o} is an existing file, not a folder")
    for i in inputs:
        ip = Path(i)
        if _same(o, ip) or o.resolve() == ip.resolve():
            raise ValueError(f"output folder {o} is the input {ip}; choose another output folder")
    if o.exists():
        if not os.access(o, os.W_OK | os.X_OK):
            raise ValueError(f"cannot write into {o}: the folder is not writable")
    else:
        _writable_parent(o)
    return o
