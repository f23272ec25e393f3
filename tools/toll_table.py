#!/usr/bin/python3
"""The toll-scheme table format of docs/toll.md, read the way avcd's loader reads it
(src/avc/pipeline/toll_scheme.cpp): for tools/axle_report.py's truth side."""
import sys

BODY = ["bike", "bus", "truck", "jeep", "van", "hatchback", "pickup", "sedan", "suv", "unknown"]


def _range(text, where, what):
    text = text.strip()
    if text == "*":
        return (float("-inf"), float("inf"))
    if text.endswith("+"):
        return (float(text[:-1]), float("inf"))
    lo, sep, hi = text.partition("-")
    if sep:
        return (float(lo), float(hi))
    return (float(text), float(text))


def load(path):
    table = {"scheme": None, "rules": [], "unclassifiable": None}
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            cols = [c.strip() for c in line.split(",")]
            where = f"{path}:{n}"
            if cols[0] == "scheme":
                table["scheme"] = cols[1]
            elif cols[0] == "class":
                table.setdefault("classes", []).append(cols[1])
            elif cols[0] == "unclassifiable":
                table["unclassifiable"] = cols[1]
            elif cols[0] == "rule":
                if len(cols) != 6:
                    sys.exit(f"{where}: a rule has 6 fields")
                bodies = None if cols[2] == "*" else set(cols[2].split("|"))
                table["rules"].append((cols[1], bodies, _range(cols[3], where, "axles"),
                                       cols[4], _range(cols[5], where, "height")))
            else:
                sys.exit(f"{where}: unknown line kind '{cols[0]}'")
    return table


def classify(table, body, axles, trailer, height_m, hofa_m):
    """trailer: None / False (none), "towed", "semi" (or True: towed)."""
    kind = "towed" if trailer is True else (trailer or None)
    for cls, bodies, ax, tr, h in table["rules"]:
        if bodies is not None and body not in bodies:
            continue
        if not (ax[0] <= axles <= ax[1]):
            continue
        if tr == "no" and kind or tr == "yes" and not kind or tr in ("semi", "towed") and tr != kind:
            continue
        if not (h[0] <= hofa_m <= h[1]):
            continue
        return cls
    return table["unclassifiable"]
