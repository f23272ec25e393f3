#!/usr/bin/python3
"""Axles, raised axles, trailers and toll classes of avcd's events against the simulator's truth
(issue 12; tools/eval_axles.sh; docs/results.md "Axles, trailers and toll classes").

  axle_report.py TRUTH.json EVENTS.jsonl [TRUTH.json EVENTS.jsonl ...] [--toll SCHEME=TABLE ...]
                 [--json OUT] [--verbose]

Events are matched to truth vehicles as in demo_report.py (largest time overlap). Prints: axle
count exact % overall and per class, the median / p90 axle position error (vehicles whose count
is right; truth positions are axle_u_m, from the body's front), raised-axle count exact %,
trailer detection (truth trailer -> event trailer) and tailgating pairs merged (two truth
vehicles matched by one event), body-class accuracy, and per --toll table the toll class of the
truth (class, axles, trailer, height) against the event's toll_class. Standard library only.
"""
import json
import statistics
import sys

from demo_report import CLASSES, load, match
import toll_table


def semi(t):
    """A tractor's semitrailer (fifth wheel, no tow bar)."""
    return bool(t.get("trailer")) and "semitrailer" in t.get("subtype", "")


def towed(t):
    """A trailer behind a tow bar across a gap."""
    return bool(t.get("trailer")) and not semi(t)


def truth_toll(table, t):
    axles = int(t.get("n_axles", 0))
    kind = "semi" if semi(t) else "towed" if towed(t) else None
    return toll_table.classify(table, t["class"], axles, kind,
                               float(t.get("height_m", 0.0)), float(t.get("height_m", 0.0)))


def main(argv):
    pairs, tolls, out_json, verbose = [], {}, None, False
    args = list(argv)
    i = 0
    files = []
    while i < len(args):
        a = args[i]
        if a == "--json":
            out_json = args[i + 1]
            i += 2
        elif a == "--toll":
            name, _, path = args[i + 1].partition("=")
            tolls[name] = toll_table.load(path)
            i += 2
        elif a == "--verbose":
            verbose = True
            i += 1
        else:
            files.append(a)
            i += 1
    if len(files) < 2 or len(files) % 2:
        sys.exit(__doc__)
    per_class = {c: [0, 0] for c in CLASSES}
    pos_err, raised_ok, n_raised_truth = [], 0, 0
    trailers, trailers_found, merged, n_vehicles, n_matched = 0, 0, 0, 0, 0
    body_ok, toll_ok = 0, {k: 0 for k in tolls}
    false_trailers = 0
    semis, semis_found, trailer_axles_ok = 0, 0, 0
    toll_n = {k: 0 for k in tolls}
    wrong = []
    for k in range(0, len(files), 2):
        truth, events = load(files[k], files[k + 1])
        t_of, _ = match(truth, events)
        n_vehicles += len(truth)
        # A tailgating pair merged: one event overlapping two truth vehicles by > 30 % each.
        for ei, e in enumerate(events):
            hits = 0
            for t in truth:
                o = min(t["t_exit_s"], e["t_end_s"]) - max(t["t_enter_s"], e["t_start_s"])
                if o > 0.3 * (t["t_exit_s"] - t["t_enter_s"]):
                    hits += 1
            if hits > 1:
                merged += 1
        for ti, t in enumerate(truth):
            if towed(t):
                trailers += 1
            if semi(t):
                semis += 1
            if ti not in t_of:
                continue
            e = events[t_of[ti]]
            n_matched += 1
            c = t["class"]
            per_class[c][1] += 1
            want = int(t.get("n_axles", 0))
            got = int(e.get("axles", 0))
            if got == want:
                per_class[c][0] += 1
                tp = sorted(t.get("axle_u_m", []))
                ep = e.get("axle_positions_m", [])
                pos_err += [abs(a - b) for a, b in zip(tp, ep)]
            else:
                wrong.append((files[k], t["id"], c, t.get("subtype"), want, got,
                              round(t.get("mean_speed_mps", 0) * 3.6), ep_fmt(e), ep_fmt_t(t)))
            rw = len(t.get("raised_axle_u_m", []))
            n_raised_truth += 1 if rw else 0
            if int(e.get("raised_axles", 0)) == rw:
                raised_ok += 1
            if towed(t) and e.get("trailer") and e.get("trailer_kind", "towed") == "towed":
                trailers_found += 1
            if semi(t) and e.get("trailer") and e.get("trailer_kind") == "semitrailer":
                semis_found += 1
            if t.get("trailer") and e.get("trailer") and int(e.get("trailer_axles", -1)) == int(t.get("trailer_axles", -2)):
                trailer_axles_ok += 1
            if e.get("trailer") and not t.get("trailer"):
                false_trailers += 1
            if e.get("class") == c:
                body_ok += 1
            for name, table in tolls.items():
                toll_n[name] += 1
                if e.get("toll_class") == truth_toll(table, t):
                    toll_ok[name] += 1
    total_ok = sum(v[0] for v in per_class.values())
    res = {
        "vehicles": n_vehicles, "matched": n_matched,
        "axles_exact_pct": 100.0 * total_ok / max(1, n_matched),
        "axles_exact_per_class": {c: (v[0], v[1]) for c, v in per_class.items() if v[1]},
        "position_error_median_m": statistics.median(pos_err) if pos_err else None,
        "position_error_p90_m": sorted(pos_err)[int(0.9 * (len(pos_err) - 1))] if pos_err else None,
        "raised_exact_pct": 100.0 * raised_ok / max(1, n_matched),
        "vehicles_with_raised_axles": n_raised_truth,
        "trailers": trailers, "trailers_found": trailers_found, "merged_events": merged,
        "false_trailers": false_trailers, "semitrailers": semis, "semitrailers_found": semis_found,
        "trailer_axles_right": trailer_axles_ok,
        "body_class_pct": 100.0 * body_ok / max(1, n_matched),
        "toll_class_pct": {k: 100.0 * toll_ok[k] / max(1, toll_n[k]) for k in tolls},
    }
    print(f"vehicles {n_vehicles}, matched {n_matched}")
    print(f"axle count exact: {res['axles_exact_pct']:.1f} % ({total_ok}/{n_matched})")
    for c, (ok, n) in res["axles_exact_per_class"].items():
        print(f"  {c:10s} {100.0 * ok / n:5.1f} % ({ok}/{n})")
    if pos_err:
        print(f"axle position error: median {res['position_error_median_m']:.3f} m, "
              f"p90 {res['position_error_p90_m']:.3f} m ({len(pos_err)} axles)")
    print(f"raised axle count exact: {res['raised_exact_pct']:.1f} % "
          f"({n_raised_truth} vehicles with raised axles)")
    print(f"trailers (behind a gap): {trailers_found}/{trailers} detected; semitrailers: {semis_found}/{semis}; "
          f"trailer axles right: {trailer_axles_ok}/{trailers + semis}; trailer flag without one: "
          f"{false_trailers}; events merging two vehicles: {merged}")
    print(f"body class accuracy: {res['body_class_pct']:.1f} %")
    for k, v in res["toll_class_pct"].items():
        print(f"toll class accuracy ({k}): {v:.1f} %")
    if verbose:
        for w in wrong:
            print("  wrong:", *w)
    if out_json:
        with open(out_json, "w", encoding="utf-8") as f:
            json.dump(res, f, indent=1)
    return 0


def ep_fmt(e):
    return [round(x, 2) for x in e.get("axle_positions_m", [])]


def ep_fmt_t(t):
    return [round(x, 2) for x in t.get("axle_u_m", [])]


if __name__ == "__main__":  # noqa
    sys.exit(main(sys.argv[1:]))
