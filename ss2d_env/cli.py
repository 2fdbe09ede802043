"""ss2d: the command line of ss2d-vision, the RoboCup SS2D simulator with rcssserver 19's visual sensor.

The module is a dispatcher: each command's logic is a function in its subpackage. Commands:
fidelity (the sensor against recorded rcssserver see messages), bench (speed), generate, train,
benchmark, pipeline (the CYRUS estimation study), rcg (real game logs), style (team styles
fitted from real logs), study (the domain-gap report), view (view policies), demo (a short game).
A user error (a bad value, a missing file, a missing optional package) is one line on stderr,
"ss2d: error: ...", with exit status 2; an interrupt is exit status 130.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

__all__ = ["main", "build_parser", "positive_int", "positive_float"]

_LEARNED_POLICIES = ("learned", "learned_team")  # shipped policies that run a torch net (as any policy file does)
_POLICY_FILES = (".safetensors", ".zip")  # trained policy files (ss2d_env.view.rl.policy_file)


def _int_at_least(text: str, minimum: int, what: str = "") -> int:
    """``int(text)`` if it is >= ``minimum``, else ``ArgumentTypeError`` naming the bound (and ``what``)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= {minimum}, got {text!r}") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"must be an integer >= {minimum}{what}, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1."""
    return _int_at_least(text, 1)


def seed_int(text: str) -> int:
    """An argparse type: a seed, an integer >= 0 (numpy's seeds are non-negative)."""
    return _int_at_least(text, 0, " (a seed)")


def positive_float(text: str) -> float:
    """An argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


def _items(text: str) -> list[str]:
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise argparse.ArgumentTypeError(f"must be a non-empty comma-separated list, got {text!r}")
    return items


def _name_list(known, what: str, also=lambda name: False):
    """An argparse type: a comma list whose items are in ``known()`` or pass ``also``."""

    def parse(text: str) -> list[str]:
        items = _items(text)
        for item in items:
            if item not in known() and not also(item):
                raise argparse.ArgumentTypeError(f"unknown {what} {item!r}; known: {', '.join(known())}")
        return items

    return parse


def _player(text: str) -> int:
    from .core.constants import player_index

    try:
        return player_index(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _players(text: str) -> list[int]:
    return [_player(t) for t in _items(text)]


def _player_names(text: str) -> list[str]:
    """``left_9,20`` -> ``["l_9", "r_9"]``: the names of the real games' per-player files."""
    from .core.constants import player_name

    return [player_name(i) for i in _players(text)]


def _teams(text: str) -> tuple[str, str]:
    from .study.generate import parse_teams

    try:
        return parse_teams(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _frames(text: str) -> tuple[int, int]:
    first, sep, stop = text.partition(":")
    try:
        frames = (int(first), int(stop))
    except ValueError:
        frames = None
    if not sep or frames is None or not 0 <= frames[0] < frames[1]:
        raise argparse.ArgumentTypeError(f"must be FIRST:STOP with 0 <= FIRST < STOP, got {text!r}")
    return frames


def _estimators() -> list[str]:
    from estimators.base import known_estimators

    return known_estimators()


def _online() -> list[str]:
    from estimators.base import online_estimators

    return list(online_estimators())


def _is_target(name: str) -> bool:
    """A ``module:Class`` estimator whose module imports (else one line saying how to make it importable)."""
    if ":" not in name:
        return False
    from estimators.base import load_target

    try:
        load_target(name)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return True


def _online_estimator(text: str) -> str:
    """An argparse type: an estimator that runs without a checkpoint (a name or module:Class)."""
    from estimators.base import check_online_estimator

    try:
        check_online_estimator(text, "--estimator")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def _policies() -> list[str]:
    from .view.policies import POLICIES

    return list(POLICIES)


def _conditions() -> list[str]:
    return ["true_state", *_policies()]


def _is_policy_file(name: str) -> bool:
    return name.endswith(_POLICY_FILES)


def _require_for_estimators(names: list[str], what: str) -> None:
    from estimators.base import learned_estimators

    from .tools.extras import require

    if any(n in learned_estimators() for n in names):
        require("torch", "torch", what=f"{what} with a learned estimator")
        require("safetensors", "torch", what=f"{what} with a learned estimator")


def _require_for_policies(names: list[str], out, what: str) -> None:
    from .tools.extras import require

    if any(n in _LEARNED_POLICIES or _is_policy_file(n) for n in names):
        require("torch", "torch", what=f"{what} with a learned policy")
        require("safetensors", "torch", what=f"{what} with a learned policy")
    if out:
        require("matplotlib", "render", what=f"{what} --out")


def _fidelity_predict(args) -> int:
    from .realgames.sensor_fidelity import predict_file

    n = predict_file(args.input, args.output, seed=args.seed)
    print(f"wrote {n} predicted see messages to {args.output}")
    return 0


def _fidelity_score(args) -> int:
    from .realgames.sensor_fidelity import format_report, read_records, score_records

    stats: dict = {}
    rep = score_records(read_records(args.recorded, stats=stats), seed=args.seed)
    if not stats["records"]:
        raise ValueError(f"{args.recorded}: no see records to score (the file is empty or only blank lines)")
    print(json.dumps(rep.as_dict()) if args.json else format_report(rep))
    return 0


def _bench_env(args) -> int:
    from .tools.speed import bench_env, format_bench_env, profile_game

    if args.profile:
        print(profile_game(cycles=args.cycles, seed=args.seed))
    res = bench_env(cycles=args.cycles, seed=args.seed, repeats=args.repeats)
    print(format_bench_env(res))
    if args.json:
        print(json.dumps(res))
    return 0


def _generate(args) -> int:
    from .study.generate import generate, generate_from_rcg

    if args.from_rcg:
        if args.permute_roles or args.formation_jitter:
            raise ValueError("--permute-roles / --formation-jitter randomise simulated teams; a real log "
                             "(--from-rcg) is played as it was")
        from .realgames.check_hear import model_heard_logs

        res = generate_from_rcg(args.from_rcg, args.out, halves=args.halves, parts=args.parts, seed=args.seed,
                                hearing=model_heard_logs)
        print(f"{res['episodes']} episodes from {len(res['logs'])} game logs written to {args.out}")
        return 0
    if args.games is None:
        raise ValueError("--games is required (or --from-rcg DIR)")
    if args.backend == "ray":
        from .tools.extras import require

        require("ray", "ray", what="ss2d generate --backend ray")
    res = generate(args.games, args.out, teams=args.teams, workers=args.workers, seed=args.seed,
                   cycles=args.cycles, backend=args.backend, ray_address=args.ray_address,
                   communication=not args.no_communication, permute_roles=args.permute_roles,
                   formation_jitter=args.formation_jitter)
    print(f"{res['generated']} games written ({res['skipped_existing']} already there) to {args.out} "
          f"in {res['wall_s']} s with {res['workers']} workers"
          + (f": {res['games_per_minute']} games/minute" if res["games_per_minute"] else ""))
    return 0


def _train(args) -> int:
    from .study.train import format_training, train_estimator

    info = train_estimator(args.estimator, args.data, args.out, epochs=args.epochs, batch=args.batch, lr=args.lr,
                           patience=args.patience, seed=args.seed, max_games=args.max_games, threads=args.threads,
                           observers=args.observers, paper_size=args.paper_size, device=args.device,
                           model_config=args.model_config, sample_every=args.sample_every)
    print(format_training(info, args.out))
    return 0


def _benchmark(args) -> int:
    from .tools.extras import require

    require("matplotlib", "render", what="ss2d benchmark")
    _require_for_estimators(args.estimators, "ss2d benchmark")
    from .study.accuracy import format_summary, run_benchmark

    summary = run_benchmark(args.data, args.estimators, args.out, checkpoint_dir=args.checkpoint_dir,
                            observers=args.observers, max_games=args.max_games, min_n=args.min_n)
    print(format_summary(summary))
    print(f"wrote {args.out}/summary.json, summary.md, errors_by_bucket.csv, heatmap_*.png, better_*.png")
    return 0


def _pipeline(args) -> int:
    from .study.pipeline import format_pipeline, run_pipeline

    res = run_pipeline(args.out, games=args.games, test_games=args.test_games, cycles=args.cycles,
                       epochs=args.epochs, seed=args.seed, workers=args.workers,
                       communication=not args.no_communication)
    print(format_pipeline(res, args.out))
    return 0


def _rcg_check_sensor(args) -> int:
    from .realgames.check_sensor import check_sensor
    from .realgames.replay import format_check_sensor

    r = check_sensor(args.game_dir, args.observers, max_frames=args.max_frames)
    print(json.dumps(r) if args.json else format_check_sensor(r))
    return 0


def _rcg_check_hear(args) -> int:
    from .realgames.check_hear import check_hear, format_check_hear

    r = check_hear(args.game_dir, observers=args.observers)
    print(json.dumps(r) if args.json else format_check_hear(r))
    return 0


def _rcg_check_physics(args) -> int:
    from .realgames.check_physics import check_physics, format_check_physics

    r = check_physics(args.game_dir, model=args.model, use_log_effort=args.use_log_effort,
                      use_log_types=args.use_log_types, max_frames=args.max_frames)
    print(json.dumps(r) if args.json else format_check_physics(r))
    return 0


def _rcg_says(args) -> int:
    from .realgames.says import format_says, says_in_game_dir

    r = says_in_game_dir(args.game_dir)
    print(json.dumps(r) if args.json else format_says(r))
    return 0


def _add_no_communication(p) -> None:
    p.add_argument("--no-communication", action="store_true",
                   help="sensor-only games: the teams neither say nor hear (default: they do, as real games)")


def _rcg_hearing(args) -> int:
    from pathlib import Path

    from .realgames.hearing_stats import format_hearing, mean_stats, real_hearing_stats

    games = {Path(d).name: real_hearing_stats(d) for d in args.games}
    if args.json:
        print(json.dumps(games))
        return 0
    rows = {}
    for name, g in games.items():
        rows.update({f"{name} {o}": st for o, st in g["observers"].items()})
        rows[f"{name} mean"] = g["mean"]
    if len(games) > 1:
        rows["all games"] = mean_stats([st for g in games.values() for st in g["observers"].values()])
    print(format_hearing({k: _as_mean(v) for k, v in rows.items()}))
    return 0


def _as_mean(st: dict) -> dict:
    """A per-observer hearing_stats result or a mean_stats result, as mean_stats' keys."""
    return {"updates_per_frame": st["updates_per_frame"], "share": st["share"]}


def _bench_hearing(args) -> int:
    from pathlib import Path

    from .realgames.hearing_stats import format_hearing, mean_stats, real_hearing_stats, simulated_hearing_stats

    sim = simulated_hearing_stats(games=args.games, cycles=args.cycles, seed=args.seed,
                                  progress=not args.json)
    rows, ref = {}, None
    if args.real:
        real = [st for d in args.real for st in real_hearing_stats(d)["observers"].values()]
        ref = "real (" + ", ".join(Path(d).name for d in args.real) + ")"
        rows[ref] = mean_stats(real)
    rows["simulated, shirts l5 l9 l10 r5 r9"] = sim["mean"]
    rows["simulated, all 20 field players"] = sim["all_field"]
    watch = {"simulated, field players": sim["ball_watch"]} if sim["ball_watch"] else {}
    if args.real:
        from .realgames.ball_watch import real_ball_watch

        for d in args.real:
            try:
                watch[f"real {Path(d).name}"] = real_ball_watch(d)["mean"]
            except FileNotFoundError:  # a game directory without see files: no ball-watch row
                pass
    if args.json:
        print(json.dumps({"simulated": sim, "real": rows.get(ref), "ball_watch": watch}))
        return 0
    print(f"{args.games} simulated games x {args.cycles} cycles (seeds from {args.seed}), communication on")
    print(format_hearing(rows, ref))
    if watch:
        print("\n| sees showing the ball | sees | ball | ball with velocity |\n|---|---|---|---|")
    for name, w in watch.items():
        print(f"| {name} | {w['sees']} | {100 * w['ball']:.1f} % | {100 * w['ball_velocity']:.1f} % |")
    return 0


def _rcg_stats(args) -> int:
    from pathlib import Path

    from .io.rcg import read_rcg
    from .realgames.game_dir import rcg_path
    from .realgames.game_stats import format_statistics, game_statistics

    rows = {}
    for path in args.games:
        p = Path(path)
        if p.is_dir():  # a game folder (gameN/raw/game.rcg.gz)
            label, path = p.name, rcg_path(p)
        else:
            label = p.parent.parent.name if p.parent.name == "raw" else p.name  # gameN/raw/game.rcg.gz -> gameN
        for side in ([None] if args.side == "both" else [args.side]):
            name = label if side is None else f"{label} {side}"
            rows[name] = game_statistics(read_rcg(path)[1], side=side)
    print(json.dumps(rows) if args.json else format_statistics(rows))
    return 0


def _style_fit(args) -> int:
    from .io.paths import check_output_file
    from .realgames.style_fit import fit_style, write_style

    out = check_output_file(args.out, inputs=args.logs)
    doc = fit_style(args.logs, args.team, bandwidth=args.bandwidth, base=args.base)
    write_style(doc, out)
    frames = doc["provenance"]["frames"]
    waits = ", ".join(f"{k} {v}" for k, v in doc["set_play_wait"].items()) or "none"
    print(f"ss2d style fit: {args.team} from {len(doc['provenance']['games'])} game(s), frames per group "
          + ", ".join(f"{k} {v}" for k, v in frames.items()) + f"; set-play waits [cycles]: {waits}; wrote {out}"
          + f" (play it with --teams style:{out},...)")
    return 0


def _style_compare(args) -> int:
    from .realgames.style_stats import compare, format_compare, plot_compare, team_stats

    stats_a, stats_b = team_stats(args.a, args.team_a), team_stats(args.b, args.team_b)
    result = compare(stats_a, stats_b)
    if args.plot:
        plot_compare(stats_a, stats_b, args.plot)
    print(json.dumps(result) if args.json else format_compare(result))
    return 0


def _study_gap(args) -> int:
    from .realgames.gap import run_gap

    return run_gap(args.sim, args.real, out=args.out, as_json=args.json, observers=args.observers,
                   max_games=args.max_games)


def _rcg_compare_beliefs(args) -> int:
    _require_for_estimators(args.estimators, "ss2d rcg compare-beliefs")
    from .realgames.compare_beliefs import compare_beliefs
    from .study.accuracy import format_summary

    s = compare_beliefs(args.game_dir, args.observers, args.estimators, args.out,
                        checkpoint_dir=args.checkpoint_dir, score_frames=args.score_frames,
                        hear=None if args.hear == "auto" else args.hear, hear_tracker=not args.sight_only_tracker)
    print(format_summary(s))
    print(f"wrote {args.out}/summary.json and summary.md (real_belief = the observing agent's own world model "
          "as its log recorded it: librcsc's, for helios-base and Cyrus2DBase players)")
    return 0


def _rcg_replay(args) -> int:
    from .tools.extras import require

    require("matplotlib", "render", what="ss2d rcg replay")
    _require_for_estimators(args.estimators, "ss2d rcg replay")
    from .realgames.replay import replay_rcg
    from .study.accuracy import format_summary

    summary = replay_rcg(args.game, args.estimators, args.out, observers=args.observers,
                         checkpoint_dir=args.checkpoint_dir, min_n=args.min_n)
    print(format_summary(summary))
    print(f"wrote {args.out}/summary.json, heatmaps and pairwise maps")
    return 0


def _rcg_write(args) -> int:
    from .io.rcg import write_episode_rcg

    n = write_episode_rcg(args.episode, args.out)
    print(f"wrote {n} shows to {args.out} (ULG6, opens in soccerwindow2/rcssmonitor)")
    return 0


def _one_torch_thread() -> None:
    """Small policy MLPs run several times faster on one thread than on contended cores."""
    try:
        import torch
    except ImportError:
        return
    torch.set_num_threads(1)


def _view_evaluate(args) -> int:
    _require_for_policies(args.policy, args.out, "ss2d view evaluate")
    from .view.evaluate import evaluate_policies, format_table

    _one_torch_thread()
    s = evaluate_policies(args.policy, episodes=args.episodes, seed=args.seed, cycles=args.cycles,
                          agent=args.agent, estimator=args.estimator, out=args.out)
    print(format_table(s))
    if args.out:
        print(f"wrote {args.out}/summary.json, summary.md, policies.png")
    return 0


def _view_goals(args) -> int:
    _require_for_policies(args.policy, args.out, "ss2d view goals")
    from .view.goals import evaluate_goals, format_goals

    _one_torch_thread()
    s = evaluate_goals(args.policy, games=args.games, seed=args.seed, cycles=args.cycles, style=args.style,
                       estimator=args.estimator, workers=args.workers, out=args.out)
    print(format_goals(s))
    if args.out:
        print(f"wrote {args.out}/goals.json, goals.md, goals.png")
    return 0


def _demo(args) -> int:
    from .tools.demo import run_demo

    run_demo(cycles=args.cycles, seed=args.seed, out=args.out)
    return 0


class _Help(argparse.ArgumentDefaultsHelpFormatter):
    """Shows "(default: X)" after every option whose default is a value (not None, not a False flag)."""

    def _get_help_string(self, action):
        if action.default is None or action.default is False or action.required:
            return action.help
        return super()._get_help_string(action)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``ss2d: error: <message>``, exit status 2, no usage dump."""

    def error(self, message):
        """Print one line naming the problem and the help to read; exit 2."""
        self.exit(2, f"ss2d: error: {message} (see: {self.prog} --help)\n")


def _command(sub, name: str, help: str, func=None, description: str | None = None) -> argparse.ArgumentParser:
    p = sub.add_parser(name, help=help, description=description or help[0].upper() + help[1:] + ".",
                       formatter_class=_Help)
    if func is not None:
        p.set_defaults(func=func)
    return p


def _estimator_options(p, default: str = "last_seen,helios,kalman") -> None:
    p.add_argument("--estimators", default=default, type=_name_list(_estimators, "estimator", _is_target),
                   help=f"comma-separated estimators, of: {', '.join(_estimators())} (or module:Class)")
    p.add_argument("--checkpoint-dir", default=None,
                   help="folder with NAME.safetensors checkpoints of the learned estimators (ss2d train)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``ss2d``."""
    from . import __version__

    parser = _Parser(prog="ss2d", description=__doc__.split("\n\n")[0].replace("\n", " "), formatter_class=_Help)
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}",
                        help="print the version of ss2d-vision and exit")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    fid = _command(sub, "fidelity", "check the sensor against recorded rcssserver see messages")
    fsub = fid.add_subparsers(dest="action", required=True, metavar="ACTION")
    p = _command(fsub, "predict", "write the project's see message for each record", _fidelity_predict)
    p.add_argument("input", help="records (.jsonl or .jsonl.gz, FORMAT.md of the rcssserver data)")
    p.add_argument("output", help="output .jsonl: {id, objects} per record")
    p.add_argument("--seed", type=seed_int, default=0, help="seed of the random omissions")
    p = _command(fsub, "score", "predict and compare with the recorded messages", _fidelity_score)
    p.add_argument("recorded", help="recorded see messages (.jsonl or .jsonl.gz)")
    p.add_argument("--seed", type=seed_int, default=0, help="seed of the random omissions")
    p.add_argument("--json", action="store_true", help="print one JSON object")

    bench = _command(sub, "bench", "speed benchmarks")
    bsub = bench.add_subparsers(dest="what", required=True, metavar="WHAT")
    p = _command(bsub, "env", "full-game cycles/s and env steps/s", _bench_env)
    p.add_argument("--cycles", type=positive_int, default=3000, help="cycles of the timed game")
    p.add_argument("--repeats", type=positive_int, default=3,
                   help="timed games with communication (the median is printed)")
    p.add_argument("--seed", type=seed_int, default=0, help="game seed")
    p.add_argument("--profile", action="store_true", help="first print where the time of one game goes (cProfile)")
    p.add_argument("--json", action="store_true", help="last line: one JSON object")
    p = _command(bsub, "hearing", "how much simulated world models live on hearing, beside real games",
                 _bench_hearing, description="Heard updates per frame and the share of belief rows last updated by "
                 "hearing per pos_count bucket (docs/hear.md), for the trackers of simulated games (the real "
                 "observers' shirts, and all field players), beside real belief files with --real.")
    p.add_argument("--games", type=positive_int, default=2, help="simulated games")
    p.add_argument("--cycles", type=positive_int, default=3000, help="cycles per game")
    p.add_argument("--seed", type=seed_int, default=100, help="seed of the first game")
    p.add_argument("--real", nargs="*", default=[], metavar="GAME_DIR",
                   help="real game directories with belief_<side>_<unum>.csv.gz (../shared/data/helios_games/game0)")
    p.add_argument("--json", action="store_true", help="print one JSON object")

    from .core.teams.scripted import STYLES

    styles = ", ".join(STYLES)
    p = _command(sub, "generate", "record N games (episodes) for training and benchmarks", _generate)
    p.add_argument("--games", type=positive_int, default=None, help="games to play (required unless --from-rcg)")
    p.add_argument("--from-rcg", default=None, metavar="DIR",
                   help="turn the real game logs below DIR into episodes instead")
    p.add_argument("--halves", action="store_true", help="with --from-rcg: one episode per half")
    p.add_argument("--parts", type=positive_int, default=1, help="with --from-rcg: cut each (half) into N episodes")
    p.add_argument("--out", required=True, help="data folder (existing complete games are kept)")
    p.add_argument("--teams", type=_teams, default="possession,pressing",
                   help=f"left,right team styles, of: {styles}, or style:PATH (a style fitted by ss2d style fit)")
    p.add_argument("--workers", type=positive_int, default=None, help="processes (default: all cores)")
    p.add_argument("--seed", type=seed_int, default=0, help="seed of game 0 (game i uses a seed derived from it)")
    p.add_argument("--cycles", type=positive_int, default=None, help="cycles per game (default: 6000, a full game)")
    p.add_argument("--backend", choices=("process", "ray"), default="process",
                   help="where games run: a local process pool, or Ray (needs the ray extra)")
    p.add_argument("--ray-address", default=None, help="ray.init(address=...) for --backend ray")
    p.add_argument("--permute-roles", action="store_true",
                   help="style randomisation: shuffle each team's field roles across unums 2..11, per game")
    p.add_argument("--formation-jitter", type=positive_float, default=0.0, metavar="M",
                   help="style randomisation: one N(0, M^2) offset [m] per field player and axis, per game")
    _add_no_communication(p)

    from estimators.base import trainable_estimators

    p = _command(sub, "train", f"train a learned estimator ({', '.join(trainable_estimators())}) on episodes", _train)
    p.add_argument("--estimator", required=True, choices=trainable_estimators(), help="which model to train")
    p.add_argument("--data", required=True, help="folder of episodes (ss2d generate)")
    p.add_argument("--out", required=True, help="checkpoint path prefix (writes .safetensors, .json, .log.csv)")
    p.add_argument("--epochs", type=positive_int, default=8, help="most epochs (early stopping may end sooner)")
    p.add_argument("--batch", type=positive_int, default=256, help="batch size (samples, or sequences for lstm)")
    p.add_argument("--lr", type=positive_float, default=1e-3, help="Adam learning rate")
    p.add_argument("--patience", type=positive_int, default=2, help="epochs without validation gain before stopping")
    p.add_argument("--seed", type=seed_int, default=0, help="seed of the split, the weights and the batches")
    p.add_argument("--max-games", type=positive_int, default=None, help="use only the first N games (default: all)")
    p.add_argument("--threads", type=positive_int, default=None, help="torch threads (default: torch's choice)")
    p.add_argument("--observers", type=_players, default=None,
                   help="players whose world models give the rows, e.g. l_9,r_9 or 9,20 (default: all 22)")
    p.add_argument("--paper-size", action="store_true", help="CYRUS 2023 layer sizes (GPU advised)")
    p.add_argument("--device", default="cpu", help="torch device, e.g. cuda")
    p.add_argument("--model-config", default=None,
                   help='JSON object of model-size overrides, e.g. \'{"hidden": [128, 64]}\'')
    p.add_argument("--sample-every", type=positive_int, default=1, metavar="N",
                   help="dnn/joint: train on every N-th cycle (cheaper epochs; lstm uses every cycle)")

    p = _command(sub, "benchmark", "estimator errors by pos_count and distance, heatmaps, speed", _benchmark)
    p.add_argument("--data", required=True, help="folder of held-out episodes")
    _estimator_options(p)
    p.add_argument("--out", required=True, help="output folder (summary.json, summary.md, heatmaps)")
    p.add_argument("--observers", type=_players, default=None,
                   help="observers scored, e.g. l_9,r_9 or 9,20 (default: l_9, the paper's)")
    p.add_argument("--max-games", type=positive_int, default=None, help="use only the first N games (default: all)")
    p.add_argument("--min-n", type=positive_int, default=30, help="rows a heatmap bin needs (else black)")

    p = _command(sub, "pipeline", "the whole study on a small default: generate, train, benchmark", _pipeline)
    p.add_argument("--out", default="out/pipeline", help="output folder")
    p.add_argument("--games", type=positive_int, default=8, help="training games")
    p.add_argument("--test-games", type=positive_int, default=2, help="held-out games and unseen-style games (each)")
    p.add_argument("--cycles", type=positive_int, default=3000, help="cycles per game")
    p.add_argument("--epochs", type=positive_int, default=6, help="most training epochs per model")
    p.add_argument("--seed", type=seed_int, default=0, help="seed of the games, splits and weights")
    p.add_argument("--workers", type=positive_int, default=None, help="processes (default: all cores)")
    _add_no_communication(p)

    rcg = _command(sub, "rcg", "rcssserver game logs: sensor replay, beliefs, study replay, export")
    rsub = rcg.add_subparsers(dest="action", required=True, metavar="ACTION")
    p = _command(rsub, "check-sensor", "replay a real game's true states through the sensor and compare with "
                 "the see messages its players received", _rcg_check_sensor)
    p.add_argument("game_dir", help="folder in the layout of shared/data/helios_games/game1")
    p.add_argument("--observers", type=_player_names, default=None,
                   help="players, e.g. l_9,r_5 (default: every see_*.csv.gz of the folder)")
    p.add_argument("--max-frames", type=positive_int, default=None, help="replay only the first N frames")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p = _command(rsub, "check-hear", "the say/hear rules on a real game's says, attention and states, "
                 "against the messages its players really heard", _rcg_check_hear)
    p.add_argument("game_dir", help="folder with raw/game.rcg[.gz], raw/game.rcl[.gz] and heard_*.txt.gz")
    p.add_argument("--observers", type=_player_names, default=None,
                   help="players, e.g. l_9,r_1 (default: every heard_*.txt.gz of the folder)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p = _command(rsub, "check-physics", "one-step replay of a real game: the rcl's commands on the rcg's "
                 "states, each object's error against the server's noise bound", _rcg_check_physics)
    p.add_argument("game_dir", help="folder with raw/game.rcg[.gz] and raw/game.rcl[.gz]")
    p.add_argument("--model", choices=("faithful", "type0"), default="faithful",
                   help="the one-step model: faithful = the core with each player's logged type, effort and "
                   "tackle outcome; type0 = the core type-blind (every player type 0, effort 1)")
    p.add_argument("--use-log-effort", action="store_true",
                   help="with --model type0: each player's effort from the rcg's (s stamina effort ...) instead of 1")
    p.add_argument("--use-log-types", action="store_true",
                   help="with --model type0: each player's heterogeneous type from the rcg's player_type lines")
    p.add_argument("--max-frames", type=positive_int, default=None, help="read only the first N frames")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p = _command(rsub, "says", "decode a real game's say messages in librcsc's formats: decode rate, counts "
                 "per type and team, positions against the truth", _rcg_says)
    p.add_argument("game_dir", help="folder with raw/game.rcl[.gz] (and truth.npz for the accuracy)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p = _command(rsub, "compare-beliefs", "estimators vs the real HELIOS world model on a real game",
                 _rcg_compare_beliefs)
    p.add_argument("game_dir", help="folder in the layout of shared/data/helios_games/game1")
    p.add_argument("--observers", type=_player_names, default="l_9",
                   help="players with see_ and belief_ files, e.g. l_9,r_9")
    _estimator_options(p)
    p.add_argument("--out", required=True, help="output folder (summary.json, summary.md)")
    p.add_argument("--score-frames", type=_frames, default=None, metavar="FIRST:STOP",
                   help="score only these frames (e.g. the second half; default: all)")
    p.add_argument("--hear", choices=("auto", "recorded", "model", "off"), default="auto",
                   help="recorded: the observer's heard_<side>_<unum>.txt.gz; model: what the hearing rules "
                   "deliver from the rcl's says; auto: recorded where there is a file, else model")
    p.add_argument("--sight-only-tracker", action="store_true",
                   help="diagnostic: the tracker does not hear (only the estimators get the heard fields)")
    p = _command(rsub, "stats", "the statistics of STATS.md (speeds, views, neck, spread, goals) of game logs",
                 _rcg_stats)
    p.add_argument("games", nargs="+", help="GAME.rcg or .rcg.gz files (real or written by ss2d rcg write) "
                   "or game folders (gameN/raw/game.rcg.gz)")
    p.add_argument("--side", choices=("both", "l", "r"), default="both", help="both teams, or one")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p = _command(rsub, "hearing-stats", "how much a real world model lives on hearing: heard updates per frame "
                 "and the share of rows last updated by hearing per pos_count bucket", _rcg_hearing)
    p.add_argument("games", nargs="+", metavar="GAME_DIR", help="game directories with belief_<side>_<unum>.csv.gz")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p = _command(rsub, "replay", "a game log's true states through the sensor, tracker and estimators",
                 _rcg_replay)
    p.add_argument("game", help="GAME.rcg or .rcg.gz")
    p.add_argument("--observers", type=_players, default="l_9", help="observers scored, e.g. l_9,r_9 or 9,20")
    _estimator_options(p)
    p.add_argument("--out", required=True, help="output folder (summary.json, heatmaps, pairwise maps)")
    p.add_argument("--min-n", type=positive_int, default=30, help="rows a heatmap bin needs (else black)")
    p = _command(rsub, "write", "save a recorded ss2d-vision game (episode) as a ULG6 .rcg", _rcg_write)
    p.add_argument("episode", help="game_NNNNN.npz from ss2d generate")
    p.add_argument("out", help="output .rcg (.rcg.gz compresses)")

    view = _command(sub, "view", "view policies (where and how wide to look)")
    vsub = view.add_subparsers(dest="action", required=True, metavar="ACTION")
    policies = ", ".join(_policies())
    p = _command(vsub, "evaluate", "estimation error and width use of view policies", _view_evaluate)
    p.add_argument("--policy", type=_name_list(_policies, "view policy", _is_policy_file),
                   default="narrow,normal,wide,round_robin,random,helios,wide_scan,learned,learned_team",
                   help=f"comma-separated policies, of: {policies}, or a trained .safetensors/.zip")
    p.add_argument("--episodes", type=positive_int, default=3, help="episodes per policy")
    p.add_argument("--seed", type=seed_int, default=100, help="first episode seed (held out from training seeds)")
    p.add_argument("--cycles", type=positive_int, default=1000, help="cycles per episode")
    p.add_argument("--agent", type=_player, default="left_9", help="the looking player, e.g. l_9 or 9")
    p.add_argument("--estimator", type=_online_estimator, default="helios",
                   help=f"estimator whose error is scored, of: {', '.join(_online())} or module:Class")
    p.add_argument("--out", default=None, help="output folder for summary.json, summary.md, policies.png")
    p = _command(vsub, "goals", "goals of a belief team looking with each policy vs a true-state team", _view_goals)
    p.add_argument("--policy", type=_name_list(_conditions, "condition", _is_policy_file),
                   default="true_state,normal,helios,learned,learned_team",
                   help=f"conditions of the belief team: true_state and/or view policies, of: {policies}, "
                        "or a trained .safetensors/.zip")
    p.add_argument("--games", type=positive_int, default=4, help="games per condition")
    p.add_argument("--seed", type=seed_int, default=500, help="first game seed")
    p.add_argument("--cycles", type=positive_int, default=6000, help="cycles per game")
    p.add_argument("--style", choices=tuple(STYLES), default="possession", help="scripted style of both teams")
    p.add_argument("--estimator", type=_online_estimator, default="helios",
                   help=f"what the belief team's players estimate with, of: {', '.join(_online())} or module:Class")
    p.add_argument("--workers", type=positive_int, default=2, help="processes")
    p.add_argument("--out", default=None, help="output folder for goals.json, goals.md, goals.png")

    style = _command(sub, "style", "team styles fitted from real game logs: fit, compare")
    ssub = style.add_subparsers(dest="action", required=True, metavar="ACTION")
    p = _command(ssub, "fit", "fit a team's style (formation per play mode, kick-off places, set-play waits) "
                 "from its real game logs", _style_fit)
    p.add_argument("logs", nargs="+", metavar="LOG",
                   help="real game folders (truth.npz or raw/game.rcg.gz), .rcg[.gz] files or folders of them")
    p.add_argument("--team", required=True,
                   help="the team's name as logged (e.g. HELIOS, helios-base, CYRUS) or left/right")
    p.add_argument("--out", required=True, help="the style file to write (JSON; play it as style:PATH)")
    p.add_argument("--bandwidth", type=positive_float, default=6.0,
                   help="[m] kernel width over ball positions of the formation regression")
    p.add_argument("--base", choices=tuple(STYLES), default="possession",
                   help="the scripted style whose other rules (ball play, chasers, views) the team keeps")
    p = _command(ssub, "compare", "how a team plays in A against B: role positions per ball zone, play-mode "
                 "shares, spread, speeds, passes", _style_compare)
    p.add_argument("a", help="an episode folder (ss2d generate), real game folder(s) or .rcg files")
    p.add_argument("b", help="the same kinds, typically the real logs")
    p.add_argument("--team-a", default=None, help="team in A: a name as logged or left/right (episodes: left)")
    p.add_argument("--team-b", default=None, help="team in B: a name as logged or left/right")
    p.add_argument("--plot", default=None, metavar="PNG", help="also draw the role positions of A and B")
    p.add_argument("--json", action="store_true", help="print one JSON object")

    study = _command(sub, "study", "the sim-to-real study: the domain-gap report")
    stsub = study.add_subparsers(dest="action", required=True, metavar="ACTION")
    p = _command(stsub, "gap", "the learned estimators' inputs and targets on simulated vs real games, "
                 "feature by feature (Wasserstein-1 distances)", _study_gap)
    p.add_argument("sim", help="episode folder of simulated games (ss2d generate)")
    p.add_argument("real", nargs="+", metavar="REAL_GAME_DIR",
                   help="real game folders (truth.npz + raw/) or episode folders of ss2d generate --from-rcg")
    p.add_argument("--observers", type=_players, default=None,
                   help="observers, e.g. l_9,r_9 (default: the real data's five field observers)")
    p.add_argument("--max-games", type=positive_int, default=None, help="use only the first N simulated games")
    p.add_argument("--out", default=None, help="folder for gap.json, gap.md and gap.png")
    p.add_argument("--json", action="store_true", help="print one JSON object")

    p = _command(sub, "demo", "a short game: score, sensing statistics and a picture", _demo)
    p.add_argument("--cycles", type=positive_int, default=1000, help="cycles to play")
    p.add_argument("--seed", type=seed_int, default=0, help="game seed")
    p.add_argument("--out", default="out/demo", help="folder for demo.png and stats.json")
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``ss2d`` console script: run one command, 0 on success, 2 on a user error."""
    from .tools.extras import MissingExtra

    try:
        args = build_parser().parse_args(argv)
        return args.func(args)
    except (ValueError, OSError, MissingExtra) as exc:
        message = " ".join(str(exc).split("\n")) or type(exc).__name__
        print(f"ss2d: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # one line: the command's own account of what was kept, if it gave one
        print(str(exc) if exc.args and str(exc) else "ss2d: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
