"""Every ``ss2d ...`` command in the docs and the README parses (issue 22: docs that drift from the CLI).

Commands in fenced code blocks are split as the shell would (line continuations joined, ``# ...``
comments, pipes and redirections dropped), usage brackets ``[--opt X]`` opened, and given to the
real parser. Nothing is run. A style file a doc's previous command writes (``style:NAME.json``) is
stood in by the shipped helios-base style, in a temporary folder.
"""

from __future__ import annotations

import re
import shlex
import shutil
from pathlib import Path

import pytest

from ss2d_env.cli import build_parser
from ss2d_env.core.teams.fitted import SHIPPED_DIR

ROOT = Path(__file__).resolve().parent.parent
DOCS = sorted((ROOT / "docs").rglob("*.md")) + [ROOT / "README.md"]


def _commands() -> list[tuple[str, str]]:
    out = []
    for f in DOCS:
        for block in re.findall(r"```[a-z]*\n(.*?)```", f.read_text(encoding="utf-8"), re.S):
            for line in re.sub(r"\\\n\s*", " ", block).splitlines():
                line = line.strip().removeprefix("$ ")
                if line.startswith("ss2d "):
                    out.append((f.relative_to(ROOT).as_posix(), line))
    return out


def _argv(line: str) -> list[str]:
    line = re.split(r"\s+#\s", line)[0]
    line = re.split(r"\s(?:\||&&|>|2>|>>)\s", line)[0]
    line = re.sub(r"\[(--[^\]]*)\]", r"\1", line)  # usage brackets: the option given
    return shlex.split(line)[1:]


COMMANDS = _commands()


def test_the_docs_hold_commands():
    assert len(COMMANDS) >= 25  # the docs' examples did not vanish from the scan


@pytest.mark.parametrize("doc, line", COMMANDS, ids=[f"{d}:{i}" for i, (d, _) in enumerate(COMMANDS)])
def test_every_documented_command_parses(doc, line, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = _argv(line)
    for arg in argv:
        for name in re.findall(r"style:([\w./-]+\.json)", arg):
            Path(name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(SHIPPED_DIR / "helios-base.json", name)
    try:
        build_parser().parse_args(argv)
    except SystemExit as exc:
        if exc.code:
            pytest.fail(f"{doc}: `{line}` does not parse: {capsys.readouterr().err.strip()}")


def test_the_docs_cite_no_file_outside_the_repository():
    outside = re.compile(r"DESIGN\.md|ESTIMATION_NOTES|SENSOR_NOTES|STATS\.md|FORMAT\.md|STYLE\.md")
    cited = [(f.name, m.group()) for f in DOCS for m in outside.finditer(f.read_text(encoding="utf-8"))]
    assert cited == []
