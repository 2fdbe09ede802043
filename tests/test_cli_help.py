"""The ss2d command's help and argument checks: every option documented, bad input = one line, exit 2."""

from __future__ import annotations

import argparse
import subprocess
import sys

import pytest

import ss2d_env
from ss2d_env import cli


def _walk(parser, path=()):
    """(command path, parser) for the parser and every sub-command below it."""
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _walk(sub, (*path, name))


def _option_block(text, option):
    """The help lines of one option: its line and the indented lines below it, up to the next option."""
    lines = text.splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.strip().startswith(option + " ") or ln.strip() == option)
    block = [lines[start]]
    for ln in lines[start + 1:]:
        if ln.lstrip().startswith("-") or not ln.strip():
            break
        block.append(ln)
    return " ".join(block)


PARSERS = list(_walk(cli.build_parser()))
COMMANDS = [path for path, _ in PARSERS]


def test_the_tree_has_every_command():
    leaves = {" ".join(p) for p in COMMANDS}
    for cmd in ("fidelity predict", "fidelity score", "bench env", "generate", "train", "benchmark", "pipeline",
                "rcg check-sensor", "rcg compare-beliefs", "rcg replay", "rcg write", "view evaluate", "view goals",
                "demo"):
        assert cmd in leaves


@pytest.mark.parametrize("path", COMMANDS, ids=lambda p: " ".join(p) or "ss2d")
def test_help_of_every_command(path, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "2000")  # one line per option: the default text is not wrapped
    with pytest.raises(SystemExit) as exc:
        cli.main([*path, "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert text.startswith("usage: ss2d") and "``" not in text
    parser = dict(PARSERS)[path]
    if path:
        assert parser.description and parser.description in " ".join(text.split())
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for choice in action._choices_actions:
                assert choice.help, f"{' '.join(path)} {choice.dest}: sub-command without help"
            continue
        assert action.help and action.help.strip(), f"{' '.join(path)} {action.option_strings or action.dest}"
        assert "``" not in action.help
        if action.option_strings and action.default not in (None, False, argparse.SUPPRESS):
            assert f"(default: {action.default})" in _option_block(text, action.option_strings[0])


def _help(*path):
    return " ".join(dict(PARSERS)[path].format_help().split())


def test_help_lists_the_registered_names():
    from estimators.base import known_estimators, online_estimators, trainable_estimators
    from ss2d_env.core.teams.scripted import STYLES
    from ss2d_env.view.policies import POLICIES

    for name in known_estimators():
        assert name in _help("benchmark") and name in _help("rcg", "replay")
    assert "{" + ",".join(trainable_estimators()) + "}" in _help("train")
    assert ", ".join(online_estimators()) + " or module:Class" in " ".join(_help("view", "evaluate").split())
    for style in STYLES:
        assert style in _help("generate") and style in _help("view", "goals")
    for policy in POLICIES:
        assert policy in _help("view", "evaluate") and policy in _help("view", "goals")


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.strip() == f"ss2d {ss2d_env.__version__}"


@pytest.mark.parametrize("text", ["1", "7", "+3"])
def test_positive_int_accepts(text):
    assert cli.positive_int(text) == int(text)


@pytest.mark.parametrize("text", ["0", "-1", "1.5", "x", ""])
def test_positive_int_refuses(text):
    with pytest.raises(argparse.ArgumentTypeError, match=">= 1"):
        cli.positive_int(text)


@pytest.mark.parametrize("text", ["0", "-1e-3", "nan", "inf", "-inf", "x"])
def test_positive_float_refuses(text):
    with pytest.raises(argparse.ArgumentTypeError, match="finite number > 0"):
        cli.positive_float(text)


def test_positive_float_accepts():
    assert cli.positive_float("3e-4") == 3e-4


BAD = {  # argv -> a word the one-line message must hold
    "unknown command": (["frob"], "invalid choice"),
    "workers 0": (["generate", "--games", "1", "--out", "{tmp}/g", "--workers", "0"], "--workers"),
    "games -1": (["generate", "--games", "-1", "--out", "{tmp}/g"], "--games"),
    "games missing": (["generate", "--out", "{tmp}/g"], "--games is required"),
    "parts 0": (["generate", "--from-rcg", "{tmp}", "--parts", "0", "--out", "{tmp}/g"], "--parts"),
    "cycles 0": (["generate", "--games", "1", "--cycles", "0", "--out", "{tmp}/g"], "--cycles"),
    "bad teams": (["generate", "--games", "1", "--teams", "possession", "--out", "{tmp}/g"], "--teams"),
    "unknown style": (["generate", "--games", "1", "--teams", "possession,tikitaka", "--out", "{tmp}/g"],
                      "tikitaka"),
    "episodes 0": (["view", "evaluate", "--episodes", "0"], "--episodes"),
    "empty policy": (["view", "evaluate", "--policy", ","], "--policy"),
    "unknown policy": (["view", "evaluate", "--policy", "narrow,psychic"], "psychic"),
    "agent 0 (ball)": (["view", "evaluate", "--agent", "0"], "--agent"),
    "agent l_12": (["view", "evaluate", "--agent", "l_12"], "l_12"),
    "online estimator": (["view", "goals", "--estimator", "dnn"], "--estimator"),
    "empty estimators": (["benchmark", "--data", "{tmp}", "--out", "{tmp}/b", "--estimators", ","], "--estimators"),
    "unknown estimator": (["benchmark", "--data", "{tmp}", "--out", "{tmp}/b", "--estimators", "oracle"], "oracle"),
    "observer 23": (["benchmark", "--data", "{tmp}", "--out", "{tmp}/b", "--observers", "9,23"], "--observers"),
    "max-games 0": (["benchmark", "--data", "{tmp}", "--out", "{tmp}/b", "--max-games", "0"], "--max-games"),
    "epochs 0": (["train", "--estimator", "dnn", "--data", "{tmp}", "--out", "{tmp}/m", "--epochs", "0"],
                 "--epochs"),
    "batch x": (["train", "--estimator", "dnn", "--data", "{tmp}", "--out", "{tmp}/m", "--batch", "x"], "--batch"),
    "lr 0": (["train", "--estimator", "dnn", "--data", "{tmp}", "--out", "{tmp}/m", "--lr", "0"], "--lr"),
    "lr nan": (["train", "--estimator", "dnn", "--data", "{tmp}", "--out", "{tmp}/m", "--lr", "nan"], "--lr"),
    "lr inf": (["train", "--estimator", "dnn", "--data", "{tmp}", "--out", "{tmp}/m", "--lr", "inf"], "--lr"),
    "train kalman": (["train", "--estimator", "kalman", "--data", "{tmp}", "--out", "{tmp}/m"], "--estimator"),
    "no data folder": (["train", "--estimator", "dnn", "--data", "{tmp}/none", "--out", "{tmp}/m"], "not found"),
    "bad JSON": (["train", "--estimator", "dnn", "--data", "{tmp}", "--out", "{tmp}/m", "--model-config", "{bad"],
                 "not valid JSON"),
    "JSON list": (["train", "--estimator", "dnn", "--data", "{tmp}", "--out", "{tmp}/m", "--model-config", "[1]"],
                  "JSON object"),
    "unknown model field": (["train", "--estimator", "dnn", "--data", "{tmp}", "--out", "{tmp}/m",
                             "--model-config", '{"hiden": [8]}'], "hiden"),
    "bad model value": (["train", "--estimator", "dnn", "--data", "{tmp}", "--out", "{tmp}/m",
                         "--model-config", '{"hidden": [0]}'], "hidden"),
    "pipeline epochs 0": (["pipeline", "--epochs", "0"], "--epochs"),
    "score frames": (["rcg", "compare-beliefs", "{tmp}", "--out", "{tmp}/c", "--score-frames", "5:3"],
                     "--score-frames"),
    "score frames text": (["rcg", "compare-beliefs", "{tmp}", "--out", "{tmp}/c", "--score-frames", "a"],
                          "--score-frames"),
    "check-sensor observer": (["rcg", "check-sensor", "{tmp}", "--observers", "x_9"], "x_9"),
    "replay missing log": (["rcg", "replay", "{tmp}/none.rcg", "--out", "{tmp}/r"], "not found"),
    "write missing episode": (["rcg", "write", "{tmp}/none.npz", "{tmp}/o.rcg"], "episode not found"),
    "demo cycles 0": (["demo", "--cycles", "0"], "--cycles"),
    "demo out is a file": (["demo", "--cycles", "5", "--out", "{tmp}/file.txt"], "file.txt"),
}


@pytest.mark.parametrize("case", BAD, ids=list(BAD))
def test_bad_arguments_give_one_line_and_exit_2(case, tmp_path, capsys):
    argv, word = BAD[case]
    (tmp_path / "file.txt").write_text("keep me")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    try:
        code = cli.main(argv)
    except SystemExit as exc:  # argparse's own checks
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ss2d: error: ") and word in lines[0], err
    assert (tmp_path / "file.txt").read_text() == "keep me"
    assert not (tmp_path / "m.safetensors").exists()


def test_keyboard_interrupt_is_one_line_exit_130(monkeypatch, capsys, tmp_path):
    import ss2d_env.tools.demo

    def stop(**kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(ss2d_env.tools.demo, "run_demo", stop)
    assert cli.main(["demo", "--out", str(tmp_path)]) == 130
    assert capsys.readouterr().err.strip().splitlines() == ["ss2d: interrupted"]


def test_console_errors_have_no_traceback(tmp_path):
    for argv in (["generate", "--games", "0", "--out", str(tmp_path)],
                 ["rcg", "replay", str(tmp_path / "none.rcg"), "--out", str(tmp_path / "r")]):
        res = subprocess.run([sys.executable, "-m", "ss2d_env", *argv], capture_output=True, text=True, timeout=120)
        assert res.returncode == 2 and "Traceback" not in res.stderr
        assert len(res.stderr.strip().splitlines()) == 1 and res.stderr.startswith("ss2d: error: ")
