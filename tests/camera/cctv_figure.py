#!/usr/bin/python3
"""Draws docs/img/cctv_tracks.png from the CCTV test's dump (AVC_CAMERA_DUMP_DIR).

  AVC_CAMERA_DUMP_DIR=/tmp/cctv_dump build/<preset>/bin/vision_cctv_test
  /usr/bin/python3 tests/camera/cctv_figure.py /tmp/cctv_dump docs/img/cctv_tracks.png

Rows: frames of the clip with the ROI (dashed), each track's box, its KLT features with their
flow since the previous frame (drawn 4x longer) and its speed; the cleaned MOG2 foreground mask
of the ROI with the same boxes. Bottom: per-frame measured, Kalman-filtered (eq. 1) and
accumulated-mean speed of a few tracks, as in the seed's Fig. 2b.
"""
import csv
import math
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROI = (0, 40, 640, 320)  # x, y, w, h (tests/camera/cctv_test.cpp)
PICTURE_FRAMES = (140, 330, 455)
FLOW_GAIN = 4.0


def read_pgm(path):
    with open(path, "rb") as f:
        data = f.read()
    parts = data.split(b"\n", 3)
    w, h = map(int, parts[1].split())
    return np.frombuffer(parts[3], dtype=np.uint8, count=w * h).reshape(h, w)


def fnum(s):
    try:
        return float(s)
    except ValueError:
        return math.nan


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    dump, out = sys.argv[1], sys.argv[2]
    rows = defaultdict(list)
    with open(f"{dump}/tracks.csv") as f:
        for r in csv.DictReader(f):
            rows[int(r["frame"])].append(r)
    finished = {}
    with open(f"{dump}/finished.csv") as f:
        for r in csv.DictReader(f):
            finished[int(r["id"])] = r
    samples = defaultdict(list)
    with open(f"{dump}/samples.csv") as f:
        for r in csv.DictReader(f):
            samples[int(r["id"])].append((fnum(r["t_s"]), fnum(r["measured_mps"]), fnum(r["kalman_mps"]), fnum(r["mean_mps"])))
    frames = [n for n in sorted(rows) if n in PICTURE_FRAMES]
    cmap = plt.get_cmap("tab10")

    fig = plt.figure(figsize=(13, 3.75 * len(frames) + 3.6), constrained_layout=True)
    gs = fig.add_gridspec(len(frames) + 1, 2, height_ratios=[1] * len(frames) + [1.1])
    shown_ids = []
    for i, n in enumerate(frames):
        img = read_pgm(f"{dump}/frame_{n}.pgm")
        roi_mask = read_pgm(f"{dump}/mask_{n}.pgm")
        mask = np.full(img.shape, 60, dtype=np.uint8)  # outside the ROI: grey
        mask[ROI[1]:ROI[1] + ROI[3], ROI[0]:ROI[0] + ROI[2]] = roi_mask
        ax = fig.add_subplot(gs[i, 0])
        ax.imshow(img, cmap="gray", vmin=0, vmax=255)
        ax.add_patch(plt.Rectangle((ROI[0], ROI[1]), ROI[2] - 1, ROI[3] - 1, fill=False, ls="--", lw=1.2, ec="yellow"))
        axm = fig.add_subplot(gs[i, 1])
        axm.imshow(mask, cmap="gray", vmin=0, vmax=255)
        by_id = defaultdict(list)
        for r in rows[n]:
            by_id[int(r["id"])].append(r)
        for tid, feats in sorted(by_id.items()):
            c = cmap(tid % 10)
            r0 = feats[0]
            x0, y0, x1, y1 = (int(r0[k]) for k in ("x0", "y0", "x1", "y1"))
            ax.add_patch(plt.Rectangle((x0 + ROI[0], y0 + ROI[1]), x1 - x0, y1 - y0, fill=False, lw=1.4, ec=c))
            axm.add_patch(plt.Rectangle((x0 + ROI[0], y0 + ROI[1]), x1 - x0, y1 - y0, fill=False, lw=1.4, ec=c))
            for r in feats:
                fx, fy, px, py = (fnum(r[k]) for k in ("fx", "fy", "px", "py"))
                ax.plot(fx + ROI[0], fy + ROI[1], "o", ms=2.6, mfc=c, mec="black", mew=0.3)
                if not math.isnan(px):
                    ax.plot([fx + ROI[0], fx + ROI[0] + FLOW_GAIN * (fx - px)], [fy + ROI[1], fy + ROI[1] + FLOW_GAIN * (fy - py)],
                            "-", lw=0.8, color=c)
            v = fnum(r0["mean_mps"])
            label = f"#{tid}"
            if not math.isnan(v):
                label += f" {abs(v) * 3.6:.0f} km/h"
            ax.text(x0 + ROI[0], y0 + ROI[1] - 3, label, color="white", fontsize=8, va="bottom",
                    bbox=dict(boxstyle="round,pad=0.15", fc=c, ec="none", alpha=0.85))
            axm.text(x0 + ROI[0], y0 + ROI[1] - 3, f"#{tid}", color="white", fontsize=8, va="bottom",
                     bbox=dict(boxstyle="round,pad=0.15", fc=c, ec="none", alpha=0.85))
            if tid not in shown_ids:
                shown_ids.append(tid)
        t_s = n / 25.0
        ax.set_title(f"frame {n} (t = {t_s:.2f} s): ROI (dashed), tracks, KLT features + flow x{FLOW_GAIN:.0f}, "
                     "accumulated mean so far", fontsize=9)
        axm.set_title(f"MOG2 foreground in the ROI (shadows excluded, opened + closed): {len(by_id)} tracks", fontsize=9)
        for a in (ax, axm):
            a.set_xticks([])
            a.set_yticks([])

    # Speed profiles of the longest valid tracks that appear in the frames above.
    ax = fig.add_subplot(gs[len(frames), :])
    cands = [t for t in shown_ids if t in finished and finished[t]["valid"] == "1"]
    cands.sort(key=lambda t: -int(finished[t]["measurements"]))
    for tid in cands[:4]:
        s = np.array(samples[tid])
        if s.size == 0:
            continue
        c = cmap(tid % 10)
        ax.plot(s[:, 0], np.abs(s[:, 1]) * 3.6, "-", lw=0.7, color=c, alpha=0.55)
        ax.plot(s[:, 0], np.abs(s[:, 2]) * 3.6, "o", ms=2.2, color=c)
        ax.plot(s[:, 0], np.abs(s[:, 3]) * 3.6, "^", ms=3.0, color=c, mfc="none")
        ax.text(s[-1, 0] + 0.1, abs(s[-1, 3]) * 3.6, f"#{tid}", color=c, fontsize=8, va="center")
    ax.plot([], [], "-", color="gray", label="measured per frame (median KLT displacement)")
    ax.plot([], [], "o", color="gray", ms=3, label="Kalman filter, eq. 1")
    ax.plot([], [], "^", color="gray", mfc="none", label="accumulated mean (the track's speed)")
    ax.legend(loc="upper left", fontsize=8, ncol=3)
    ax.set_xlabel("time on the clip (s)")
    ax.set_ylabel("speed (km/h), nominal geometry")
    ax.grid(alpha=0.3)
    ax.set_title("speed profiles of the longest tracks shown above (cf. Gómez et al. 2015, Fig. 2b); "
                 "the track that slows to 15 km/h is a bus pulling in at the stop on the right", fontsize=9)
    ymax = ax.get_ylim()[1]
    ax.set_ylim(0, min(ymax, 120))
    fig.suptitle("traffic_cctv_640x360_25fps.mp4 through the speed estimator (nominal camera geometry: docs/camera.md)",
                 fontsize=11)
    fig.savefig(out, dpi=72)
    print(f"cctv_figure: wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
