"""sense_body against the recorded rcssserver messages (sense_body_samples)."""

from __future__ import annotations

import gzip
import json
import math
import re

from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.core.sense_body import format_sense_body, sense_body

from .conftest import DATA


def _samples():
    with gzip.open(DATA / "sense_body_slice.jsonl.gz", "rt") as fh:
        return [json.loads(line) for line in fh]


def test_speed_and_head_angle_match_server():
    rows = _samples()
    head_ok = speed_ok = dir_ok = 0
    for r in rows:
        t = r["truth"]
        sb = sense_body((t["vx"], t["vy"]), math.radians(t["body_deg"]), math.radians(t["neck_deg"]), 1,
                        t["stamina"])
        m = re.search(r"\(speed (\S+) (\S+)\) \(head_angle (\S+)\)", r["raw"])
        # the samples' neck_deg is rounded to 1e-6: an integer there may be the server's x.99999...
        ambiguous = abs(t["neck_deg"] - round(t["neck_deg"])) < 1e-5
        head_ok += int(m.group(3)) == sb["head_angle"] or (ambiguous and abs(int(m.group(3)) - sb["head_angle"]) == 1)
        speed_ok += m.group(1) == "%g" % sb["speed"][0]
        dir_ok += int(m.group(2)) == sb["speed"][1]
    n = len(rows)
    assert n >= 400
    assert head_ok == n
    assert speed_ok >= 0.995 * n  # the rest: log rounding of tiny velocities (SENSOR_NOTES 2.8)
    assert dir_ok >= 0.95 * n


def test_match_sense_body_message_parses():
    m = Match(MatchConfig(max_cycles=30), seed=0)
    for _ in range(20):
        m.step()
    text = format_sense_body(m.cycle, m.sense_body(9))
    assert text.startswith(f"(sense_body {m.cycle} (view_mode high ")
    assert re.search(r"\(dash \d+\) \(turn \d+\)", text)
    counts = m.sense_body(9)["counters"]
    assert counts["dash"] + counts["turn"] + counts["kick"] + counts["catch"] >= 1
