"""Ship trained checkpoints as the package's pretrained ones, with their provenance.

``python benchmarks/ship_pretrained.py CKPT_DIR DATA_DIR [DATA_DIR ...] --names dnn [--command "..."]``
copies ``CKPT_DIR/NAME.safetensors`` + ``NAME.json`` (checked by loading them) into
``estimators/learned/pretrained/`` and writes ``provenance.json`` there: for each data folder its
``dataset.json`` (teams, seeds, cycles, the styles' sha256) and its episodes' count, the styles'
files with their sha256, each checkpoint's training config and log (from ``NAME.train.json``), the
git commit and the command that trained them. Only simulated data is accepted: the shipped
checkpoints are simulation only (real games judge them).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import subprocess
from pathlib import Path

from estimators.learned.checkpoint import PRETRAINED_DIR, load_checkpoint
from ss2d_env.io.episodes import episode_paths


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("checkpoints")
    ap.add_argument("data", nargs="+", help="the simulated data folders the checkpoints were trained on")
    ap.add_argument("--names", default="dnn")
    ap.add_argument("--command", default="", help="the commands that made the data and trained the checkpoints")
    ap.add_argument("--wall-s", type=float, default=None, help="measured training wall time [s]")
    args = ap.parse_args(argv)
    data = []
    for d in args.data:
        meta = json.loads((Path(d) / "dataset.json").read_text())
        if meta.get("kind") != "ss2d generate":
            raise SystemExit(f"{d}: not simulated games (kind {meta.get('kind')!r}); pretrained is simulation only")
        data.append({"folder": Path(d).name, "episodes": len(episode_paths(d)),
                     **{k: meta.get(k) for k in ("teams", "seed", "cycles", "communication", "style_sha256",
                                                 "package_version")}})
    from ss2d_env.core.teams.fitted import SHIPPED_DIR

    styles = {p.stem: {"sha256": _sha(p), "fitted_from": json.loads(p.read_text())["provenance"]["games"]}
              for p in sorted(SHIPPED_DIR.glob("*.json"))}
    PRETRAINED_DIR.mkdir(parents=True, exist_ok=True)
    ckpts = {}
    for name in args.names.split(","):
        src = Path(args.checkpoints) / name
        load_checkpoint(src)  # refuses a bad checkpoint before anything is copied
        for suffix in (".safetensors", ".json"):
            shutil.copyfile(src.with_suffix(suffix), PRETRAINED_DIR / f"{name}{suffix}")
        train = src.with_suffix(".train.json")
        ckpts[name] = {"sha256": _sha(PRETRAINED_DIR / f"{name}.safetensors"),
                       "train": json.loads(train.read_text()) if train.exists() else None}
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    prov = {"what": "ss2d-vision pretrained estimators: trained on simulated games only (fitted team styles)",
            "checkpoints": ckpts, "data": data, "styles": styles, "git_commit": commit,
            "command": args.command, "training_wall_s": args.wall_s}
    (PRETRAINED_DIR / "provenance.json").write_text(json.dumps(prov, indent=1) + "\n")
    print(f"shipped {', '.join(ckpts)} into {PRETRAINED_DIR}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
