"""The ``ss2d`` command: a thin dispatcher over library functions.

``ss2d fidelity predict IN OUT`` / ``ss2d fidelity score FILE`` (sensor against rcssserver),
``ss2d bench env`` (speed), ``ss2d demo`` (a short game: score, sensing statistics, a picture).
"""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["main"]


def _fidelity_predict(args) -> int:
    from .realgames.sensor_fidelity import predict_file

    n = predict_file(args.input, args.output, seed=args.seed)
    print(f"wrote {n} predicted see messages to {args.output}")
    return 0


def _fidelity_score(args) -> int:
    from .realgames.sensor_fidelity import format_report, read_records, score_records

    rep = score_records(read_records(args.recorded), seed=args.seed)
    if args.json:
        print(json.dumps(rep.as_dict()))
    else:
        print(format_report(rep))
    return 0


def _bench_env(args) -> int:
    from .tools.speed import bench_env

    if args.profile:
        import cProfile
        import pstats

        from .core.match import Match, MatchConfig

        match = Match(MatchConfig(max_cycles=args.cycles), seed=args.seed)
        prof = cProfile.Profile()
        prof.enable()
        while not match.done:
            match.step()
        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(15)
    res = bench_env(cycles=args.cycles, seed=args.seed)
    print(f"full game (22 observers sensing + tracking): {res['full_game_cycles_per_s']:.0f} cycles/s")
    print(f"SS2DVision-v0:                               {res['gym_steps_per_s']:.0f} steps/s")
    print(f"PettingZoo parallel env (22 agents):         {res['parallel_steps_per_s']:.0f} steps/s")
    if args.json:
        print(json.dumps(res))
    return 0


def _generate(args) -> int:
    from .study.generate import generate, generate_from_rcg, parse_teams

    if args.from_rcg:
        res = generate_from_rcg(args.from_rcg, args.out, halves=args.halves, parts=args.parts, seed=args.seed)
        print(f"{res['episodes']} episodes from {len(res['logs'])} game logs written to {args.out}")
        return 0
    if args.games is None:
        raise ValueError("--games is required (or --from-rcg DIR)")
    res = generate(args.games, args.out, teams=parse_teams(args.teams), workers=args.workers, seed=args.seed,
                   cycles=args.cycles, backend=args.backend, ray_address=args.ray_address)
    print(f"{res['generated']} games written ({res['skipped_existing']} already there) to {args.out} "
          f"in {res['wall_s']} s with {res['workers']} workers"
          + (f": {res['games_per_minute']} games/minute" if res["games_per_minute"] else ""))
    return 0


def _train(args) -> int:
    from estimators.learned.models import PAPER_SIZES
    from estimators.learned.train import TrainConfig, train

    model = dict(PAPER_SIZES.get(args.estimator, {})) if args.paper_size else {}
    if args.model_config:
        model.update(json.loads(args.model_config))
    observers = [int(o) for o in args.observers.split(",")] if args.observers else list(range(1, 23))
    cfg = TrainConfig(estimator=args.estimator, data=args.data, out=args.out, epochs=args.epochs, batch=args.batch,
                      lr=args.lr, patience=args.patience, seed=args.seed, max_games=args.max_games,
                      threads=args.threads, observers=observers, model=model, device=args.device)
    info = train(cfg)
    print(f"saved {args.out}.safetensors (+ .json, .log.csv): best validation error "
          f"{info['best_val_error_m']:.2f} m after {info['epochs_run']} epochs, "
          f"{info['samples_per_s']:.0f} samples/s, {info['wall_s']:.0f} s")
    return 0


def _benchmark(args) -> int:
    from .study.accuracy import format_summary, run_benchmark

    observers = [int(o) for o in args.observers.split(",")] if args.observers else None
    summary = run_benchmark(args.data, [e.strip() for e in args.estimators.split(",") if e.strip()], args.out,
                            checkpoint_dir=args.checkpoint_dir, observers=observers, max_games=args.max_games,
                            min_n=args.min_n)
    print(format_summary(summary))
    print(f"wrote {args.out}/summary.json, summary.md, errors_by_bucket.csv, heatmap_*.png, better_*.png")
    return 0


def _pipeline(args) -> int:
    from .study.accuracy import format_summary
    from .study.pipeline import run_pipeline

    res = run_pipeline(args.out, games=args.games, test_games=args.test_games, cycles=args.cycles,
                       epochs=args.epochs, seed=args.seed, workers=args.workers)
    s = res["held_out"]
    print("\nHeld-out games, players seen by left_9, mean error [m]:")
    print(format_summary(s).split("### players: mean error [m] by distance")[0])
    print(f"timings: {res['timings']}")
    print(f"wrote {args.out}/pipeline.md and {args.out}/benchmark_*/ (summary.json, heatmaps, pairwise maps)")
    return 0


def _rcg_check_sensor(args) -> int:
    from .realgames.check_sensor import check_sensor

    obs = [o.strip() for o in args.observers.split(",")] if args.observers else None
    r = check_sensor(args.game_dir, obs, max_frames=args.max_frames)
    if args.json:
        print(json.dumps(r))
        return 0
    print(f"{r['messages']} see messages replayed: object lists {100 * r['object_lists']:.4f} %")
    for cls in ("dist", "dir", "chg", "bodyhead"):
        print(f"  {cls:9s} {100 * r[cls]:.4f} % of {r[cls + '_n']}")
    for m in r["first_mismatches"][:10]:
        print(f"  {m['observer']} frame {m['frame']} {m['what']}: recorded {m['recorded']} vs {m['predicted']}")
    return 0


def _rcg_compare_beliefs(args) -> int:
    from .realgames.compare_beliefs import compare_beliefs
    from .study.accuracy import format_summary

    frames = tuple(int(v) for v in args.score_frames.split(":")) if args.score_frames else None
    if frames is not None and (len(frames) != 2 or frames[0] >= frames[1]):
        raise ValueError(f"--score-frames must be FIRST:STOP, got {args.score_frames!r}")
    s = compare_beliefs(args.game_dir, [o.strip() for o in args.observers.split(",")],
                        [e.strip() for e in args.estimators.split(",") if e.strip()], args.out,
                        checkpoint_dir=args.checkpoint_dir, score_frames=frames)
    print(format_summary(s))
    print(f"wrote {args.out}/summary.json and summary.md (real_helios = the agents' own librcsc belief)")
    return 0


def _rcg_replay(args) -> int:
    import tempfile

    from .io.episodes import write_episode
    from .io.rcg import rcg_episodes
    from .study.accuracy import format_summary, run_benchmark

    observers = [_observer_index(o) for o in args.observers.split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        for i, ep in enumerate(rcg_episodes(args.game)):
            write_episode(f"{tmp}/game_{i:05d}.npz", ep)
        summary = run_benchmark(tmp, [e.strip() for e in args.estimators.split(",") if e.strip()], args.out,
                                checkpoint_dir=args.checkpoint_dir, observers=observers, min_n=args.min_n)
    print(format_summary(summary))
    print(f"wrote {args.out}/summary.json, heatmaps and pairwise maps")
    return 0


def _observer_index(name: str) -> int:
    """``left_9`` / ``l_9`` / ``9`` -> object index (1..22)."""
    name = name.strip()
    if name.isdigit():
        return int(name)
    side, unum = name.split("_")
    if side not in ("l", "r", "left", "right") or not 1 <= int(unum) <= 11:
        raise ValueError(f"observer must look like l_9, right_5 or 9, got {name!r}")
    return int(unum) + (0 if side in ("l", "left") else 11)


def _rcg_write(args) -> int:
    from .io.episodes import read_episode
    from .io.rcg import episode_frames, write_rcg

    ep = read_episode(args.episode)
    n = write_rcg(args.out, episode_frames(ep), teams=tuple(ep.meta.get("team_names", ("TeamA", "TeamB"))),
                  server_param=ep.meta.get("params"))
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
    from .view.evaluate import evaluate_policies, format_table

    _one_torch_thread()

    names = [n.strip() for n in args.policy.split(",") if n.strip()]
    s = evaluate_policies(names, episodes=args.episodes, seed=args.seed, cycles=args.cycles,
                          agent=_observer_index(args.agent), estimator=args.estimator, out=args.out)
    print(format_table(s))
    if args.out:
        print(f"wrote {args.out}/summary.json, summary.md, policies.png")
    return 0


def _view_goals(args) -> int:
    from .view.goals import evaluate_goals, format_goals

    _one_torch_thread()

    names = [n.strip() for n in args.policy.split(",") if n.strip()]
    s = evaluate_goals(names, games=args.games, seed=args.seed, cycles=args.cycles, style=args.style,
                       estimator=args.estimator, workers=args.workers, out=args.out)
    print(format_goals(s))
    if args.out:
        print(f"wrote {args.out}/goals.json, goals.md, goals.png")
    return 0


def _demo(args) -> int:
    from .tools.demo import run_demo

    run_demo(cycles=args.cycles, seed=args.seed, out=args.out)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``ss2d``."""
    parser = argparse.ArgumentParser(prog="ss2d", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    fid = sub.add_parser("fidelity", help="check the sensor against recorded rcssserver see messages")
    fsub = fid.add_subparsers(dest="action", required=True)
    p = fsub.add_parser("predict", help="write the project's see message for each record")
    p.add_argument("input", help="records (.jsonl or .jsonl.gz, FORMAT.md of the rcssserver data)")
    p.add_argument("output", help="output .jsonl: {id, objects} per record")
    p.add_argument("--seed", type=int, default=0, help="seed of the random omissions")
    p.set_defaults(func=_fidelity_predict)
    p = fsub.add_parser("score", help="predict and compare with the recorded messages")
    p.add_argument("recorded")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_fidelity_score)

    bench = sub.add_parser("bench", help="speed benchmarks")
    bsub = bench.add_subparsers(dest="what", required=True)
    p = bsub.add_parser("env", help="full-game cycles/s and env steps/s")
    p.add_argument("--cycles", type=int, default=3000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--profile", action="store_true", help="print where the time goes first")
    p.add_argument("--json", action="store_true", help="last line: one JSON object")
    p.set_defaults(func=_bench_env)

    p = sub.add_parser("generate", help="record N games (episodes) for training and benchmarks")
    p.add_argument("--games", type=int, default=None)
    p.add_argument("--from-rcg", default=None, help="turn the real game logs below DIR into episodes instead")
    p.add_argument("--halves", action="store_true", help="with --from-rcg: one episode per half")
    p.add_argument("--parts", type=int, default=1, help="with --from-rcg: cut each (half) into N episodes")
    p.add_argument("--out", required=True, help="data folder (existing complete games are kept)")
    p.add_argument("--teams", default="possession,pressing", help="left,right styles")
    p.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--cycles", type=int, default=None, help="cycles per game (default 6000)")
    p.add_argument("--backend", choices=("process", "ray"), default="process")
    p.add_argument("--ray-address", default=None, help="ray.init(address=...) for --backend ray")
    p.set_defaults(func=_generate)

    p = sub.add_parser("train", help="train a learned estimator (dnn, lstm, joint) on episodes")
    from estimators.base import learned_estimators

    p.add_argument("--estimator", required=True, choices=learned_estimators())
    p.add_argument("--data", required=True, help="folder of episodes (ss2d generate)")
    p.add_argument("--out", required=True, help="checkpoint path prefix (writes .safetensors, .json, .log.csv)")
    p.add_argument("--epochs", type=int, default=8)
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--patience", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--max-games", type=int, default=None)
    p.add_argument("--threads", type=int, default=None, help="torch threads")
    p.add_argument("--observers", default=None, help="object indices, e.g. 9,20 (default: all 22)")
    p.add_argument("--paper-size", action="store_true", help="CYRUS 2023 layer sizes (GPU advised)")
    p.add_argument("--device", default="cpu", help="torch device, e.g. cuda")
    p.add_argument("--model-config", default=None, help='JSON overrides, e.g. \'{"hidden": [128, 64]}\'')
    p.set_defaults(func=_train)

    p = sub.add_parser("benchmark", help="estimator errors by pos_count and distance, heatmaps, speed")
    p.add_argument("--data", required=True, help="folder of held-out episodes")
    p.add_argument("--estimators", default="last_seen,helios,kalman")
    p.add_argument("--checkpoint-dir", default=None, help="folder with dnn/lstm/joint checkpoints")
    p.add_argument("--out", required=True)
    p.add_argument("--observers", default=None, help="object indices (default: 9, the paper's left_9)")
    p.add_argument("--max-games", type=int, default=None)
    p.add_argument("--min-n", type=int, default=30, help="rows a heatmap bin needs (else black)")
    p.set_defaults(func=_benchmark)

    p = sub.add_parser("pipeline", help="the whole study on a small default: generate, train, benchmark")
    p.add_argument("--out", default="out/pipeline")
    p.add_argument("--games", type=int, default=8, help="training games")
    p.add_argument("--test-games", type=int, default=2, help="held-out games and unseen-style games (each)")
    p.add_argument("--cycles", type=int, default=3000)
    p.add_argument("--epochs", type=int, default=6)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=None)
    p.set_defaults(func=_pipeline)

    rcg = sub.add_parser("rcg", help="rcssserver game logs: sensor replay, export")
    rsub = rcg.add_subparsers(dest="action", required=True)
    p = rsub.add_parser("check-sensor", help="replay a real game's true states through the sensor, "
                        "compare with the see messages its players received")
    p.add_argument("game_dir", help="folder in the layout of shared/data/helios_games/game1")
    p.add_argument("--observers", default=None, help="e.g. l_9,r_5 (default: every see_*.csv.gz)")
    p.add_argument("--max-frames", type=int, default=None)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_rcg_check_sensor)
    p = rsub.add_parser("compare-beliefs", help="estimators vs the real HELIOS world model on a real game")
    p.add_argument("game_dir")
    p.add_argument("--observers", default="l_9", help="e.g. l_9,r_9")
    p.add_argument("--estimators", default="last_seen,helios,kalman")
    p.add_argument("--checkpoint-dir", default=None)
    p.add_argument("--out", required=True)
    p.add_argument("--score-frames", default=None, help="FIRST:STOP frames to score (e.g. the second half)")
    p.set_defaults(func=_rcg_compare_beliefs)
    p = rsub.add_parser("replay", help="a game log's true states through the sensor, tracker and estimators")
    p.add_argument("game", help="GAME.rcg or .rcg.gz")
    p.add_argument("--observers", default="l_9")
    p.add_argument("--estimators", default="last_seen,helios,kalman")
    p.add_argument("--checkpoint-dir", default=None)
    p.add_argument("--out", required=True)
    p.add_argument("--min-n", type=int, default=30)
    p.set_defaults(func=_rcg_replay)
    p = rsub.add_parser("write", help="save a recorded ss2d-vision game (episode) as a ULG6 .rcg")
    p.add_argument("episode", help="game_NNNNN.npz from ss2d generate")
    p.add_argument("out", help="output .rcg")
    p.set_defaults(func=_rcg_write)

    view = sub.add_parser("view", help="view policies (where and how wide to look)")
    vsub = view.add_subparsers(dest="action", required=True)
    p = vsub.add_parser("evaluate", help="estimation error and width use of view policies")
    p.add_argument("--policy", default="narrow,normal,wide,round_robin,random,helios,wide_scan,learned,learned_team",
                   help="comma-separated names (narrow normal wide round_robin random helios wide_scan learned "
                        "learned_team) "
                        "or a trained .zip")
    p.add_argument("--episodes", type=int, default=3)
    p.add_argument("--seed", type=int, default=100, help="first episode seed (held out from training seeds)")
    p.add_argument("--cycles", type=int, default=1000)
    p.add_argument("--agent", default="left_9")
    p.add_argument("--estimator", default="helios")
    p.add_argument("--out", default=None)
    p.set_defaults(func=_view_evaluate)
    p = vsub.add_parser("goals", help="goals of a belief team looking with each policy vs a true-state team")
    p.add_argument("--policy", default="true_state,normal,helios,learned,learned_team",
                   help="conditions: true_state and/or view policies of the belief team")
    p.add_argument("--games", type=int, default=4)
    p.add_argument("--seed", type=int, default=500)
    p.add_argument("--cycles", type=int, default=6000)
    p.add_argument("--style", default="possession", help="scripted style of both teams")
    p.add_argument("--estimator", default="helios", help="what the belief team's players estimate with")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", default=None)
    p.set_defaults(func=_view_goals)

    p = sub.add_parser("demo", help="a short game: score, sensing statistics and a picture")
    p.add_argument("--cycles", type=int, default=1000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="out/demo", help="folder for demo.png and stats.json")
    p.set_defaults(func=_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``ss2d`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"ss2d: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
