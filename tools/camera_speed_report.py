#!/usr/bin/python3
"""The camera speed's tail (issue 15): |speed error| per class, per speed band, per colour and
per motion kind, from avcd's events joined with the simulator's ground truth.

  camera_speed_report.py TRUTH.json EVENTS.jsonl [TRUTH.json EVENTS.jsonl ...]

Events are matched to truth vehicles as in tools/demo_report.py (its load() and match(): one
reader of both files for every report). The error of a vehicle is |event speed_mps - truth
mean_speed_mps| / truth mean_speed_mps, over every matched vehicle whatever its speed_source
(a fallback is an error the lane sees); the count of non-camera sources is printed. Bands are
by the true mean speed over the pass: 0-10, 10-30, 30-60, 60+ km/h. Also the error against the
event's speed_quality (samples, coverage). Standard library only; exit 2 on unreadable input.
"""
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from demo_report import CLASSES, load, match  # noqa: E402

BANDS = [(0, 10), (10, 30), (30, 60), (60, 1e9)]


def q(xs, p):
    """The p-quantile, nearest rank (xs non-empty)."""
    xs = sorted(xs)
    return xs[min(len(xs) - 1, max(0, int(round(p * (len(xs) - 1)))))]


def row(name, errs):
    if not errs:
        return f"  {name:<22} {0:>4}"
    return (f"  {name:<22} {len(errs):>4}  median {100 * statistics.median(errs):5.1f} %  p90 {100 * q(errs, 0.9):5.1f} %"
            f"  max {100 * max(errs):6.1f} %")


def main(argv):
    if len(argv) < 3 or len(argv) % 2 == 0:
        sys.exit(__doc__)
    rows = []  # (truth vehicle, event)
    for k in range(1, len(argv), 2):
        truth, events = load(argv[k], argv[k + 1])
        t_of, _ = match(truth, events)
        missed = sum(1 for i in range(len(truth)) if i not in t_of)
        print(f"{argv[k]}: {len(truth)} vehicles, {len(events)} events, {missed} without an event")
        rows += [(truth[ti], events[ei]) for ti, ei in t_of.items()]
    err = lambda t, e: abs(e["speed_mps"] - t["mean_speed_mps"]) / t["mean_speed_mps"]
    all_e = [err(t, e) for t, e in rows]
    src = {}
    for _, e in rows:
        src[e["speed_source"]] = src.get(e["speed_source"], 0) + 1
    print(f"matched {len(rows)}; speed sources: " + ", ".join(f"{k} {v}" for k, v in sorted(src.items())))
    print("|speed error| (issue 15 targets over all: median <= 1.5 %, p90 <= 5 %, max <= 10 %)")
    print(row("all", all_e))
    print("per class:")
    for c in CLASSES:
        print(row(c, [err(t, e) for t, e in rows if t["class"] == c]))
    print("per true speed band (km/h):")
    for lo, hi in BANDS:
        name = f"{lo}-{hi}" if hi < 1e8 else f"{lo}+"
        print(row(name, [err(t, e) for t, e in rows if lo <= 3.6 * t["mean_speed_mps"] < hi]))
    print("per colour:")
    for col in sorted({t.get("colour", "?") for t, _ in rows}):
        print(row(col, [err(t, e) for t, e in rows if t.get("colour", "?") == col]))
    print("per motion kind:")
    for kind in sorted({t["speed_profile"].get("kind", "?") for t, _ in rows}):
        print(row(kind, [err(t, e) for t, e in rows if t["speed_profile"].get("kind", "?") == kind]))
    print("against the event's speed_quality:")
    qual = [(t, e, e.get("speed_quality") or {}) for t, e in rows]
    print(row("samples < 10", [err(t, e) for t, e, s in qual if (s.get("samples") or 0) < 10]))
    print(row("coverage < 0.9 or null", [err(t, e) for t, e, s in qual if s.get("coverage") is None or s["coverage"] < 0.9]))
    print(row("coverage >= 0.9", [err(t, e) for t, e, s in qual if s.get("coverage") is not None and s["coverage"] >= 0.9]))
    if any("doubtful" in s for _, _, s in qual):
        print(row("doubtful", [err(t, e) for t, e, s in qual if s.get("doubtful")]))
        print(row("not doubtful", [err(t, e) for t, e, s in qual if not s.get("doubtful")]))
    print("largest errors:")
    for t, e in sorted(rows, key=lambda r: -err(*r))[:8]:
        s = e.get("speed_quality") or {}
        signed = (e["speed_mps"] - t["mean_speed_mps"]) / t["mean_speed_mps"]
        print(f"  {100 * signed:+6.1f} %  {t['class']:<9} {t.get('colour', '?'):<7} {t['speed_profile'].get('kind', '?'):<12}"
              f" true {3.6 * t['mean_speed_mps']:5.1f} km/h, avcd {3.6 * e['speed_mps']:5.1f} ({e['speed_source']}),"
              f" length {t['length_m']:.1f} m; samples {s.get('samples')}, coverage {s.get('coverage')}"
              + (", doubtful" if s.get("doubtful") else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
