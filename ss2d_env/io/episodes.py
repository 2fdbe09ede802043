"""Data-set episodes: one recorded game per file, and the replay that rebuilds observations.

An episode is ``game_NNNNN.npz`` (numpy, compressed) plus ``game_NNNNN.json`` (sidecar). The
npz holds, for cycles 0..T, the true state of the 23 objects (ball, left_1..11, right_1..11;
global frame, float64 so that the sensor can be replayed bit for bit): ``pos`` (T+1, 23, 2) [m],
``vel`` [m/cycle], ``body``, ``neck`` (T+1, 23) [rad]; every player's ``view_width`` (0/1/2),
``focus`` (distance [m], direction [rad]) and ``saw`` (a see that cycle); ``play_mode`` (index
into ``PLAY_MODES``) and ``score``; with communication, ``heard_speaker`` (whom each listener
heard), ``wait_requests`` (who said helios-base's wait request) and ``recovery`` (the players'
stamina recovery: it decides the recovery message), the last two optional (older episodes lack
them and were played without those messages). An episode made from a real game log with its
text log (``io.rcg.rcg_episodes``, ``ss2d generate --from-rcg``) carries instead the real game's
hearing: ``heard_rcl_speaker`` (whom each listener heard, -1 none) and ``heard_rcl_text`` (the
real say text, bytes), both optional and together. What each player saw is rebuilt exactly by
:func:`replay_observations`: the sidecar keeps the sensor's own random stream seed, and the
sensor is a pure function of the state and that stream. The sidecar also holds the params,
the teams, the seed, the game index and the package version.

Writing is atomic and ordered (:func:`write_episode`): the npz first, then the sidecar, each
through a temp file and a rename, and the sidecar carries the SHA-256 of the npz bytes
(``npz_sha256``). A killed writer therefore leaves either no sidecar or an old one that does not
match the new npz, and :func:`read_episode` refuses both (a torn pair is detected). The npz
bytes are a pure function of the arrays (fixed zip timestamps), so the same game gives the same
file. :func:`read_episode` checks everything it reads (sidecar keys and version, array names,
shapes and finiteness, the hash) and raises ``ValueError`` naming the file and the problem.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.audio import AudioChannel, ball_velocity_changed
from ..core.constants import COUNT_MAX
from ..core.match import Match, MatchConfig, sense_and_track
from ..core.params import ServerParams
from ..core.referee import PLAY_MODES
from ..core.tracker import Tracker
from .atomic import atomic_write_bytes, atomic_write_text

__all__ = ["Episode", "record_game", "write_episode", "read_episode", "check_episode", "replay_observations",
           "episode_paths", "EPISODE_VERSION"]

EPISODE_VERSION = 1
# array name -> shape after the leading cycle axis (T+1)
_ARRAYS = {"pos": (23, 2), "vel": (23, 2), "body": (23,), "neck": (23,), "view_width": (23,), "focus": (23, 2),
           "saw": (23,), "play_mode": (), "score": (2,)}
# present when the game was played with communication (meta "communication": true): whom each
# listener heard each cycle (object index of the speaker, -1 none), so the replay hears the same
_HEARING_ARRAYS = {"heard_speaker": (23,)}
# optional (checked when present): who said helios-base's wait request each cycle (games recorded
# before the wait requests existed have none, and were played without them: replayed without)
_OPTIONAL_ARRAYS = {"wait_requests": (23,), "recovery": (23,)}
# (the players' stamina recovery, whose fall below recover_init - 0.002 makes the current sender
# say helios-base's recovery message outside play_on: it changes what else fits in the message)
# optional, both or neither (real games with their rcl): the speaker each listener heard (object
# index, -1 none) and the say text it heard (bytes), by the server's rules on the real says
_RCL_HEARING = {"heard_rcl_speaker": (23,), "heard_rcl_text": (23,)}
_FINITE = ("pos", "vel", "body", "neck", "focus")  # float arrays that must hold no NaN or inf
_SIDECAR_KEYS = {"format": str, "version": int, "cycles": int, "sensor_seed": int, "params": dict}
_HASH_KEY = "npz_sha256"  # written by write_episode, checked and dropped by read_episode
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)  # fixed timestamps: the npz bytes depend on the arrays only


@dataclass
class Episode:
    """A recorded game: arrays (see the module docstring) and the sidecar metadata."""

    arrays: dict
    meta: dict

    @property
    def cycles(self) -> int:
        """Number of recorded cycles after the initial state (T)."""
        return len(self.arrays["pos"]) - 1

    @property
    def params(self) -> ServerParams:
        """The ServerParams the game was played with."""
        return ServerParams.from_mapping(self.meta["params"])


def record_game(config: MatchConfig | dict | None, seed: int, *, game_index: int = 0,
                progress=None) -> Episode:
    """Play one game and record it."""
    match = Match(config, seed=seed)
    t_total = match.end_cycle
    shape = (t_total + 1, 23)
    rec = {"pos": np.zeros(shape + (2,)), "vel": np.zeros(shape + (2,)), "body": np.zeros(shape),
           "neck": np.zeros(shape), "view_width": np.zeros(shape, np.int8), "focus": np.zeros(shape + (2,)),
           "saw": np.zeros(shape, bool), "play_mode": np.zeros(t_total + 1, np.int8),
           "score": np.zeros((t_total + 1, 2), np.int16)}
    talk = match.config.communication
    if talk:
        rec["heard_speaker"] = np.full(shape, -1, np.int8)
        rec["wait_requests"] = np.zeros(shape, bool)
        rec["recovery"] = np.ones(shape)

    def snap(t: int) -> None:
        f = match.field
        rec["pos"][t], rec["vel"][t], rec["body"][t], rec["neck"][t] = f.pos, f.vel, f.body, f.neck
        rec["view_width"][t] = match.view_width
        rec["focus"][t, :, 0], rec["focus"][t, :, 1] = match.focus_dist, match.focus_dir
        rec["saw"][t] = match.saw
        rec["play_mode"][t] = PLAY_MODES.index(match.referee.play_mode)
        rec["score"][t] = match.referee.score
        if talk:
            rec["heard_speaker"][t] = match.audio.heard_speaker
            if match.wait_requests is not None:
                rec["wait_requests"][t] = match.wait_requests
            rec["recovery"][t] = match.energy.recovery

    snap(0)
    for t in range(1, t_total + 1):
        match.step()
        snap(t)
        if progress is not None:
            progress(1)
    from .. import __version__

    cfg = match.config
    meta = {
        "format": "ss2d-vision episode", "version": EPISODE_VERSION, "package_version": __version__,
        "game_index": game_index, "seed": seed, "sensor_seed": match.sensor_seed, "cycles": t_total,
        "teams": [cfg.left_team, cfg.right_team], "team_names": list(cfg.team_names),
        "sensor_mode": cfg.sensor_mode, "landmarks": cfg.landmarks, "self_localization": cfg.self_localization,
        "params": dataclasses.asdict(cfg.params),
        "communication": cfg.communication,
        "player_type_assignment": cfg.player_types,
        "player_types": [t.as_dict() for t in match.player_types],
        "player_type_ids": [int(v) for v in match.type_ids],
        "final_score": list(match.referee.score),
    }
    return Episode(rec, meta)


def _npz_bytes(arrays: dict) -> bytes:
    """The arrays as npz bytes (compressed, loadable by ``np.load``), with fixed zip timestamps."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, value in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            with zf.open(info, "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, np.asanyarray(value), allow_pickle=False)
    return buf.getvalue()


def write_episode(path: str | os.PathLike[str], episode: Episode) -> None:
    """Write ``path`` (.npz) and its sidecar (.json) atomically, the sidecar last.

    The sidecar holds the npz's SHA-256, so a pair torn by a kill between the two renames (a new
    npz beside an old sidecar) is refused by :func:`read_episode` rather than read as one game.
    """
    path = Path(path)
    data = _npz_bytes(episode.arrays)
    meta = {**episode.meta, _HASH_KEY: hashlib.sha256(data).hexdigest()}
    atomic_write_bytes(path, data)
    atomic_write_text(path.with_suffix(".json"), json.dumps(meta, indent=1))


def _read_sidecar(side: Path) -> dict:
    try:
        meta = json.loads(side.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{side}: corrupt sidecar ({getattr(exc, 'msg', exc)})") from None
    if not isinstance(meta, dict):
        raise ValueError(f"{side}: corrupt sidecar (a JSON object expected, got {type(meta).__name__})")
    if meta.get("format") != "ss2d-vision episode":
        raise ValueError(f"{side}: not an ss2d-vision episode sidecar (format {meta.get('format')!r})")
    for key, kind in _SIDECAR_KEYS.items():
        if key not in meta:
            raise ValueError(f"{side}: sidecar lacks the key {key!r}")
        if not isinstance(meta[key], kind) or isinstance(meta[key], bool):
            raise ValueError(f"{side}: sidecar key {key!r} must be of type {kind.__name__}, got {meta[key]!r}")
    if meta["version"] != EPISODE_VERSION:
        raise ValueError(f"{side}: unknown episode version {meta['version']} (this reader knows {EPISODE_VERSION})")
    if meta["cycles"] < 0:
        raise ValueError(f"{side}: sidecar key 'cycles' must be >= 0, got {meta['cycles']}")
    try:
        ServerParams.from_mapping(meta["params"])
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{side}: bad params ({exc})") from None
    return meta


def _open_pair(path: Path) -> tuple[dict, bytes]:
    """The checked sidecar and the npz bytes of the episode ``path``."""
    side = path.with_suffix(".json")
    if not path.exists():
        raise FileNotFoundError(f"episode not found: {path}")
    if not side.exists():
        raise ValueError(f"{path}: no sidecar {side.name} (an unfinished or foreign file)")
    return _read_sidecar(side), path.read_bytes()


def _check_hash(path: Path, meta: dict, data: bytes) -> None:
    """Drop the sidecar's npz hash from ``meta``; raise if ``data`` is not that npz (a torn pair)."""
    digest = meta.pop(_HASH_KEY, None)
    if digest is not None and hashlib.sha256(data).hexdigest() != digest:
        raise ValueError(f"{path}: the npz is not the one its sidecar {path.with_suffix('.json').name} was "
                         "written with (a torn pair or a modified file)")


def _check_shapes(path: Path, meta: dict, shapes: dict) -> None:
    n = meta["cycles"] + 1
    expected = dict(_ARRAYS)
    if meta.get("communication"):
        expected.update(_HEARING_ARRAYS)
    expected.update({k: v for k, v in _OPTIONAL_ARRAYS.items() if k in shapes})
    if any(k in shapes for k in _RCL_HEARING):
        expected.update(_RCL_HEARING)  # the two come together
    for name, tail in expected.items():
        if name not in shapes:
            raise ValueError(f"{path}: episode lacks the array {name!r}"
                             + (" (the sidecar says the game was played with communication)"
                                if name in _HEARING_ARRAYS else
                                " (it comes with the other real-game hearing array)" if name in _RCL_HEARING else ""))
        if tuple(shapes[name]) != (n, *tail):
            raise ValueError(f"{path}: array {name!r} has shape {tuple(shapes[name])}, expected {(n, *tail)} "
                             f"(the sidecar says {meta['cycles']} cycles)")


def read_episode(path: str | os.PathLike[str]) -> Episode:
    """Read and check an episode; any problem raises ``ValueError`` naming the file and the problem.

    Refused: a missing, corrupt, ``null`` or incomplete sidecar, an unknown version, a truncated
    or corrupt npz, an npz that is not the one the sidecar was written with (a torn pair), a
    missing array or one whose shape disagrees with the sidecar's ``cycles``, NaN or inf states.

    Raises:
        FileNotFoundError: ``path`` does not exist.
        ValueError: any of the problems above.
    """
    path = Path(path)
    meta, data = _open_pair(path)
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError) as exc:
        raise ValueError(f"{path}: corrupt or truncated episode ({exc})") from None
    # np.load hands back a member that is not npy data as raw bytes
    odd = [k for k, v in arrays.items() if not isinstance(v, np.ndarray)]
    if odd:
        raise ValueError(f"{path}: corrupt or truncated episode (member {odd[0]!r} is not npy data)")
    _check_hash(path, meta, data)
    _check_shapes(path, meta, {k: v.shape for k, v in arrays.items()})
    for name in _FINITE:
        bad = ~np.isfinite(arrays[name])
        if bad.any():
            t = int(np.argwhere(bad)[0][0])
            raise ValueError(f"{path}: array {name!r} holds NaN or inf (first at cycle {t})")
    if "heard_rcl_speaker" in arrays:
        spk, text = arrays["heard_rcl_speaker"], arrays["heard_rcl_text"]
        if spk.dtype.kind not in "iu" or (spk.size and (spk.min() < -1 or spk.max() > 22)):
            raise ValueError(f"{path}: array 'heard_rcl_speaker' must hold object indices -1..22")
        if text.dtype.kind != "S":
            raise ValueError(f"{path}: array 'heard_rcl_text' must hold bytes, got dtype {text.dtype}")
    return Episode(arrays, meta)


def check_episode(path: str | os.PathLike[str]) -> dict:
    """Check an episode without decompressing its arrays and return its sidecar (``ss2d generate``'s resume).

    The checks of :func:`read_episode` except the NaN/inf scan: the sidecar, the npz opens, it is
    the one the sidecar was written with (SHA-256: the bytes are exactly those written), and its
    arrays have the expected names and shapes (read from the ``.npy`` headers). A sidecar without
    a hash (an older writer) makes it read the file in full. ~10 ms for a 4 MB full game.

    Raises:
        FileNotFoundError: ``path`` does not exist.
        ValueError: as :func:`read_episode`.
    """
    path = Path(path)
    meta, data = _open_pair(path)
    if _HASH_KEY not in meta:
        return read_episode(path).meta
    shapes = {}
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            members = set(zf.namelist())
            for name in (*_ARRAYS, *_HEARING_ARRAYS, *_OPTIONAL_ARRAYS, *_RCL_HEARING):
                if f"{name}.npy" in members:
                    with zf.open(f"{name}.npy") as fh:
                        version = np.lib.format.read_magic(fh)
                        if version not in ((1, 0), (2, 0)):
                            raise ValueError(f"npy format version {version} in {name}.npy")
                        read = np.lib.format.read_array_header_1_0 if version == (1, 0) else \
                            np.lib.format.read_array_header_2_0
                        shapes[name] = read(fh)[0]
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as exc:
        raise ValueError(f"{path}: corrupt or truncated episode ({exc})") from None
    _check_hash(path, meta, data)
    _check_shapes(path, meta, shapes)
    return meta


def episode_paths(folder: str | os.PathLike[str]) -> list[Path]:
    """The complete episodes (npz with a sidecar) of a folder, sorted by name."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"data folder not found: {folder}")
    return sorted(p for p in folder.glob("game_*.npz") if p.with_suffix(".json").exists())


def replay_observations(episode: Episode, observers: list[int] | np.ndarray) -> dict:
    """Rebuild the tracker slots of ``observers`` (object indices 1..22) for every cycle.

    Returns arrays over cycles 0..T: ``pos`` (T+1, K, 23, 2), ``vel``, ``body`` (T+1, K, 23),
    ``counts`` (T+1, 4, K, 23) (pos/seen_pos/vel/body counts), ``seen``, ``ident``, ``dist_error``
    (T+1, K, 23),
    identical to what the live match's trackers held (all observers are replayed because they
    share the sensor's random stream; only the requested rows are kept). Episodes with hearing
    (simulated with communication, or a real game with its rcl: ``heard_rcl_speaker``/``_text``,
    each heard say decoded with librcsc's formats as the live match decodes them, then
    ``Tracker.hear``) add ``heard_pos``, ``heard_vel`` (T+1, K, 23, 2), ``heard_count`` and
    ``heard_from`` (T+1, K, 23); an episode without hearing replays sight only, as before.
    """
    a, meta = episode.arrays, episode.meta
    params = episode.params
    observers = np.asarray(observers, dtype=np.int64)
    if observers.ndim != 1 or len(observers) == 0 or observers.min() < 1 or observers.max() > 22:
        raise ValueError(f"observers must be object indices 1..22, got {observers.tolist()}")
    tracker = Tracker(params, np.arange(1, 23))
    rng = np.random.default_rng(meta["sensor_seed"])
    rows = observers - 1
    n = len(a["pos"])
    k = len(rows)
    out = {"pos": np.zeros((n, k, 23, 2)), "vel": np.zeros((n, k, 23, 2)), "body": np.zeros((n, k, 23)),
           "counts": np.zeros((n, 4, k, 23), np.int32), "seen": np.zeros((n, k, 23), bool),
           "ident": np.zeros((n, k, 23), bool), "dist_error": np.zeros((n, k, 23))}
    gaussian = meta.get("sensor_mode") == "gaussian"
    audio = None
    if meta.get("communication") and "heard_speaker" in a:
        # the live match's hearing, with the server's recorded picks (the says follow from the
        # replayed world models; the stamina they append is not recorded and has no effect on them)
        audio = AudioChannel(params, np.random.default_rng(0))
        for name, shape in (("heard_pos", (n, k, 23, 2)), ("heard_vel", (n, k, 23, 2))):
            out[name] = np.full(shape, np.nan)
        out["heard_count"] = np.zeros((n, k, 23), np.int64)
        out["heard_from"] = np.zeros((n, k, 23), np.int64)
    rcl_heard = audio is None and "heard_rcl_speaker" in a
    if rcl_heard:  # a real game's hearing: the recorded speakers and their real says
        for name, shape in (("heard_pos", (n, k, 23, 2)), ("heard_vel", (n, k, 23, 2))):
            out[name] = np.full(shape, np.nan)
        out["heard_count"] = np.zeros((n, k, 23), np.int64)
        out["heard_from"] = np.zeros((n, k, 23), np.int64)
        h_pos, h_vel = np.full((23, 23, 2), np.nan), np.full((23, 23, 2), np.nan)
        h_count, h_from = np.full((23, 23), COUNT_MAX, np.int64), np.full((23, 23), -1, np.int64)
        decoded: dict = {}
    prev_ball_vel = np.zeros(2)
    modes = a["play_mode"].astype(np.int64)
    kick_offs = {i for i, name in enumerate(PLAY_MODES) if name.startswith("kick_off")}
    for t in range(n):
        if t > 0 and modes[t] in kick_offs and modes[t] != modes[t - 1]:
            tracker.forget_players()  # as the live match at each kick-off (Match._kick_off)
        sense_and_track(params, rng, tracker, a["saw"][t], a["pos"][t], a["vel"][t], a["body"][t], a["neck"][t],
                        a["view_width"][t].astype(np.int64), a["focus"][t, :, 0], a["focus"][t, :, 1],
                        gaussian=gaussian, landmarks=bool(meta.get("landmarks", False)),
                        self_localization=bool(meta.get("self_localization", False)))
        if audio is not None:
            changed = ball_velocity_changed(prev_ball_vel, a["vel"][t, 0], params.ball_decay)
            wait = a["wait_requests"][t] if "wait_requests" in a else None
            audio.step(tracker, t, PLAY_MODES[int(a["play_mode"][t])] == "play_on", a["pos"][t], a["vel"][t],
                       a["body"][t], np.full(23, params.stamina_max), changed,
                       choices=a["heard_speaker"][t].astype(np.int64),
                       wait=wait if wait is not None and wait.any() else None,
                       recovery=a["recovery"][t] if "recovery" in a else None)
            out["heard_pos"][t] = audio.heard_pos[observers]
            out["heard_vel"][t] = audio.heard_vel[observers]
            out["heard_count"][t] = audio.heard_count[observers]
            out["heard_from"][t] = audio.heard_from[observers]
        elif rcl_heard:
            _hear_rcl(tracker, a["heard_rcl_speaker"][t], a["heard_rcl_text"][t], h_pos, h_vel, h_count, h_from,
                      decoded)
            out["heard_pos"][t] = h_pos[observers]
            out["heard_vel"][t] = h_vel[observers]
            out["heard_count"][t] = h_count[observers]
            out["heard_from"][t] = h_from[observers]
        prev_ball_vel = a["vel"][t, 0]
        out["pos"][t] = tracker.pos[rows]
        out["vel"][t] = tracker.vel[rows]
        out["body"][t] = tracker.body[rows]
        out["counts"][t] = tracker.counts[:, rows]
        out["seen"][t] = tracker.seen[rows]
        out["ident"][t] = tracker.ident[rows]
        out["dist_error"][t] = tracker.dist_error[rows]
    return out


def _hear_rcl(tracker, speaker, text, h_pos, h_vel, h_count, h_from, decoded: dict) -> None:
    """One cycle of a real game's recorded hearing into ``tracker`` and the heard arrays (in place).

    ``speaker`` (23,) whom each listener heard (-1 none), ``text`` (23,) the says (bytes). Each say
    is decoded once (``decoded``: (speaker, text) -> heard objects) by the live match's decoder
    (``AudioChannel._objects``: librcsc's formats, the items before a bad one kept); an item about
    the listener itself is ignored; then ``Tracker.hear_many`` as the match's audio channel does.
    """
    h_pos.fill(np.nan)
    h_vel.fill(np.nan)
    h_from.fill(-1)
    np.minimum(h_count + 1, COUNT_MAX, out=h_count)
    lis = np.flatnonzero(np.asarray(speaker) >= 0)
    lis = lis[lis > 0]
    if not len(lis):
        return
    for li in lis:
        key = (int(speaker[li]), bytes(text[li]))
        objs = decoded.get(key)
        if objs is None:
            objs = decoded[key] = AudioChannel._objects(key[0], key[1].decode("latin-1"))
        for o in objs:
            if o.index == li:
                continue
            h_pos[li, o.index] = o.pos
            h_vel[li, o.index] = o.vel if o.vel is not None else (np.nan, np.nan)
            h_from[li, o.index] = key[0]
            h_count[li, o.index] = 0
    tracker.hear_many(lis, h_pos[lis], h_vel[lis])
