#!/usr/bin/python3
"""Joins avcd's events with the simulator's ground truth (the README's main job, tools/demo.sh).

  demo_report.py TRUTH.json EVENTS.jsonl [--json OUT]

Each event is matched to the truth vehicle whose pass [t_enter_s, t_exit_s] overlaps the
event's [t_start_s, t_end_s] the most (both on the recording's clock); a truth vehicle gets at
most one event. Prints one line per vehicle (true class, predicted class, confidence, speed
and its source, length) and a summary: detections, accuracy over the detected vehicles,
per-class recall, the confusion matrix, speed and length errors. Standard library only.
Exit status 0 when the files could be read, 2 otherwise (bad input names the file).
"""
import json
import statistics
import sys

CLASSES = ["bike", "bus", "truck", "jeep", "van", "hatchback", "pickup", "sedan", "suv"]


def load(truth_path, events_path):
    try:
        with open(truth_path, encoding="utf-8") as f:
            truth = json.load(f)["vehicles"]
    except (OSError, ValueError, KeyError) as e:
        sys.exit(f"demo_report: {truth_path}: cannot read the ground truth ({e})")
    events = []
    try:
        with open(events_path, encoding="utf-8") as f:
            for n, line in enumerate(f, 1):
                if line.strip():
                    try:
                        events.append(json.loads(line))
                    except ValueError as e:
                        sys.exit(f"demo_report: {events_path}:{n}: not a JSON event ({e})")
    except OSError as e:
        sys.exit(f"demo_report: {events_path}: {e}")
    return truth, events


def overlap(a0, a1, b0, b1):
    return max(0.0, min(a1, b1) - max(a0, b0))


def match(truth, events):
    """Greedy by overlap, largest first: {truth index: event index}."""
    pairs = []
    for ti, t in enumerate(truth):
        for ei, e in enumerate(events):
            o = overlap(t["t_enter_s"], t["t_exit_s"], e["t_start_s"], e["t_end_s"])
            if o > 0:
                pairs.append((o, ti, ei))
    pairs.sort(reverse=True)
    t_of, e_used = {}, set()
    for _, ti, ei in pairs:
        if ti in t_of or ei in e_used:
            continue
        t_of[ti] = ei
        e_used.add(ei)
    return t_of, e_used


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    truth, events = load(argv[1], argv[2])
    t_of, e_used = match(truth, events)
    conf = [[0] * (len(CLASSES) + 1) for _ in CLASSES]  # last column: unknown (rejected / no decision)
    speed_err, length_err, sources, unknown = [], [], {}, 0
    print(f"{'veh':>4} {'true':>9} {'predicted':>10} {'conf':>5}  {'true km/h':>9} {'avcd km/h':>9} {'source':>9}"
          f"  {'true len':>8} {'avcd len':>8}")
    for ti, t in enumerate(truth):
        ei = t_of.get(ti)
        true_kmh = 3.6 * t["mean_speed_mps"]
        if ei is None:
            print(f"{t['id']:>4} {t['class']:>9} {'(missed)':>10} {'':>5}  {true_kmh:9.1f}")
            continue
        e = events[ei]
        ok = e["class"] == t["class"]
        if e["class"] in CLASSES:
            conf[CLASSES.index(t["class"])][CLASSES.index(e["class"])] += 1
        else:  # "unknown": no decision, or rejected below the reject threshold (counted wrong)
            conf[CLASSES.index(t["class"])][len(CLASSES)] += 1
            unknown += 1
        speed_err.append(abs(e["speed_mps"] - t["mean_speed_mps"]) / t["mean_speed_mps"])
        length_err.append(abs(e["length_m"] - t["length_m"]) / t["length_m"])
        sources[e["speed_source"]] = sources.get(e["speed_source"], 0) + 1
        print(f"{t['id']:>4} {t['class']:>9} {e['class']:>10} {e['confidence']:5.2f}  {true_kmh:9.1f}"
              f" {3.6 * e['speed_mps']:9.1f} {e['speed_source']:>9}  {t['length_m']:8.2f} {e['length_m']:8.2f}"
              f"{'' if ok else ('   <- rejected (manual review), best guess ' + e.get('best_guess', '?')) if e['class'] == 'unknown' else '   <- wrong'}")
    extra = [e for i, e in enumerate(events) if i not in e_used]
    for e in extra:
        print(f"   - {'(none)':>9} {e['class']:>10} {e['confidence']:5.2f}  {'':>9} {3.6 * e['speed_mps']:9.1f}"
              f" {e['speed_source']:>9}  {'':>8} {e['length_m']:8.2f}   <- no vehicle in the truth"
              f" (t {e['t_start_s']:.2f}-{e['t_end_s']:.2f} s)")

    detected = sum(sum(r) for r in conf)
    correct = sum(conf[i][i] for i in range(len(CLASSES)))
    present = [i for i in range(len(CLASSES)) if sum(conf[i]) > 0]
    recalls = {CLASSES[i]: conf[i][i] / sum(conf[i]) for i in present}
    print()
    print(f"vehicles {len(truth)}, events {len(events)}, detected {detected}, missed {len(truth) - detected},"
          f" events without a vehicle {len(extra)}, class unknown {unknown}")
    if detected:
        print(f"accuracy {correct}/{detected} = {100.0 * correct / detected:.1f} % of the detected vehicles"
              f" ({correct}/{len(truth)} = {100.0 * correct / len(truth):.1f} % of all vehicles, a missed one counted wrong);"
              f" macro-averaged per-class accuracy {100.0 * statistics.mean(recalls.values()):.1f} %"
              f" over the {len(present)} classes present")
        print(f"speed error: median {100 * statistics.median(speed_err):.1f} %, max {100 * max(speed_err):.1f} %"
              f" (sources: {', '.join(f'{k} {v}' for k, v in sorted(sources.items()))});"
              f" length error: median {100 * statistics.median(length_err):.1f} %")
        print("confusion (rows: true class, columns: predicted):")
        short = [c[:5] for c in CLASSES] + ["unkn"]
        print(" " * 10 + " ".join(f"{s:>5}" for s in short))
        for i in present:
            print(f"{CLASSES[i]:>9} " + " ".join(f"{v:>5}" if v else f"{'.':>5}" for v in conf[i]))
    if len(argv) > 4 and argv[3] == "--json":
        with open(argv[4], "w", encoding="utf-8") as f:
            json.dump({"vehicles": len(truth), "events": len(events), "detected": detected, "correct": correct,
                       "extra_events": len(extra), "recall": recalls, "confusion": conf, "classes": CLASSES,
                       "speed_error_median": statistics.median(speed_err) if speed_err else None,
                       "length_error_median": statistics.median(length_err) if length_err else None}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
