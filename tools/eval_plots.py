#!/usr/bin/python3
"""Plots for avc-eval's report.json (Debian's python3-matplotlib, no other dependency).

usage: tools/eval_plots.py REPORT_DIR/report.json OUT_DIR
       tools/eval_plots.py --table LABEL=REPORT_DIR/report.json [LABEL=...]

Writes, per head H in the report:
  confusion_H.png  confusion matrix (rows: true class, columns: predicted class, plus "none"),
                   cells coloured by the row-normalised rate and labelled with counts;
  pr_H.png         one-vs-rest precision-recall curve of every class, from the per-class scores;
and for all heads together:
  pr_curves.png    micro-averaged precision-recall curve per head (all (vehicle, class) pairs
                   ranked by score), the way seed 000's fig. 3 compares descriptors, with the
                   80 % precision line the paper reads recall at;
  pr_summary.json  average precision and recall at >= 80 % precision, per head and class;
  reject.png       the reject option: precision on the accepted vehicles against coverage (share
                   accepted) over thresholds 0..1, per head, the threshold in force marked
                   (reports without a "reject" block are skipped).
With --table: prints a markdown table, one row per report (LABEL), with the overall accuracy
and the macro-averaged per-class accuracy of every head.
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def pr_curve(pairs):
    """pairs: [(score, is_positive)]. Returns (recall, precision) lists, ties processed together."""
    pairs = sorted(pairs, key=lambda p: -p[0])
    positives = sum(1 for _, y in pairs if y)
    if positives == 0:
        return [], []
    recall, precision = [0.0], [1.0]
    tp = fp = 0
    i = 0
    while i < len(pairs):
        j = i
        while j < len(pairs) and pairs[j][0] == pairs[i][0]:
            if pairs[j][1]:
                tp += 1
            else:
                fp += 1
            j += 1
        recall.append(tp / positives)
        precision.append(tp / (tp + fp))
        i = j
    return recall, precision


def average_precision(recall, precision):
    """Step-wise area (precision at each recall increment), as in Sokolova & Lapalme's AP."""
    ap = 0.0
    for k in range(1, len(recall)):
        ap += (recall[k] - recall[k - 1]) * precision[k]
    return ap


def recall_at_precision(recall, precision, p_min=0.8):
    best = 0.0
    for r, p in zip(recall, precision):
        if p >= p_min:
            best = max(best, r)
    return best


def table(args):
    heads = ["svm", "vote", "vfh"]
    print("| model | K | " + " | ".join("%s acc. / macro" % h for h in heads) + " |")
    print("|---|---|" + "---|" * len(heads))
    for arg in args:
        label, path = arg.rsplit("=", 1)
        with open(path) as f:
            r = json.load(f)
        cells = []
        for h in heads:
            if h in r["heads"]:
                cells.append("%.3f / **%.3f**" % (r["heads"][h]["accuracy"], r["heads"][h]["macro_accuracy"]))
            else:
                cells.append("-")
        print("| %s | %d | %s |" % (label, r["model"]["vocab"], " | ".join(cells)))
    return 0


def main():
    if len(sys.argv) >= 2 and sys.argv[1] == "--table":
        return table(sys.argv[2:])
    if len(sys.argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    with open(sys.argv[1]) as f:
        report = json.load(f)
    out = sys.argv[2]
    os.makedirs(out, exist_ok=True)
    names = report["class_names"]
    heads = list(report["heads"].keys())
    preds = report["predictions"]
    title_model = "%s (%s)" % (report["model"]["id"], os.path.basename(str(report["data"]).rstrip("/")))
    summary = {}
    fig_all, ax_all = plt.subplots(figsize=(6.4, 5.2))
    for head in heads:
        h = report["heads"][head]
        conf = h["confusion"]
        present = [c for c in range(len(names)) if sum(conf[c]) > 0 or any(conf[t][c] for t in range(len(names)))]
        cols = present + [len(names)]
        # Confusion matrix.
        fig, ax = plt.subplots(figsize=(7.2, 6.0))
        rates = []
        for t in present:
            row_sum = max(1, sum(conf[t]))
            rates.append([conf[t][c] / row_sum for c in cols])
        ax.imshow(rates, cmap="Blues", vmin=0.0, vmax=1.0)
        for i, t in enumerate(present):
            for j, c in enumerate(cols):
                n = conf[t][c]
                if n:
                    ax.text(j, i, str(n), ha="center", va="center", fontsize=8,
                            color="white" if rates[i][j] > 0.5 else "black")
        ax.set_xticks(range(len(cols)))
        ax.set_xticklabels([names[c] for c in present] + ["none"], rotation=45, ha="right")
        ax.set_yticks(range(len(present)))
        ax.set_yticklabels([names[c] for c in present])
        ax.set_xlabel("predicted class")
        ax.set_ylabel("true class")
        ax.set_title("%s head: accuracy %.3f, macro-averaged per-class accuracy %.3f\n%s"
                     % (head, h["accuracy"], h["macro_accuracy"], title_model), fontsize=9)
        fig.tight_layout()
        fig.savefig(os.path.join(out, "confusion_%s.png" % head), dpi=110)
        plt.close(fig)

        # Per-class one-vs-rest PR curves and the micro-averaged curve.
        fig, ax = plt.subplots(figsize=(6.4, 5.2))
        micro = []
        summary[head] = {"classes": {}}
        for c in present:
            pairs = []
            for p in preds:
                if head not in p:
                    continue
                s = p[head]["scores"][c]
                y = p["truth"] == names[c]
                pairs.append((s, y))
                micro.append((s, y))
            r, pr = pr_curve(pairs)
            if not r:
                continue
            ap = average_precision(r, pr)
            summary[head]["classes"][names[c]] = {"average_precision": ap,
                                                  "recall_at_precision_0.8": recall_at_precision(r, pr)}
            ax.plot(r, pr, drawstyle="steps-post", label="%s (AP %.2f)" % (names[c], ap))
        ax.axhline(0.8, color="grey", linestyle=":", linewidth=1)
        finish_unit_plot(fig, ax, "recall", "precision", "%s head, one-vs-rest per class\n%s" % (head, title_model), 7,
                         os.path.join(out, "pr_%s.png" % head))
        r, pr = pr_curve(micro)
        ap = average_precision(r, pr)
        r80 = recall_at_precision(r, pr)
        summary[head]["micro_average_precision"] = ap
        summary[head]["micro_recall_at_precision_0.8"] = r80
        summary[head]["macro_accuracy"] = h["macro_accuracy"]
        ax_all.plot(r, pr, drawstyle="steps-post",
                    label="%s: macro acc. %.3f, AP %.3f, recall@P80 %.3f" % (head, h["macro_accuracy"], ap, r80))
    ax_all.axhline(0.8, color="grey", linestyle=":", linewidth=1)
    finish_unit_plot(fig_all, ax_all, "recall", "precision",
                     "Precision-recall per head (micro-averaged over classes)\n%s" % title_model, 8,
                     os.path.join(out, "pr_curves.png"))
    plot_reject(report, heads, title_model, out)
    with open(os.path.join(out, "pr_summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    print("eval_plots: wrote %s" % ", ".join(
        sorted(n for n in os.listdir(out) if n.endswith(".png") or n == "pr_summary.json")))
    return 0


def finish_unit_plot(fig, ax, xlabel, ylabel, title, legend_size, path):
    """Axes [0, 1.02] x [0, 1.02], labels, title, legend at the lower left; saves and closes."""
    ax.set_xlim(0, 1.02)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=legend_size, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_reject(report, heads, title_model, out):
    """Coverage-precision curves of the reject option (avc-eval's heads.H.reject)."""
    rejects = {h: report["heads"][h]["reject"] for h in heads if "reject" in report["heads"][h]}
    if not rejects:
        return
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    for head, r in rejects.items():
        rows = [t for t in r["table"] if t["coverage"] > 0]
        line, = ax.plot([t["coverage"] for t in rows], [t["precision"] for t in rows], marker=".",
                        label="%s: at %.3f coverage %.3f, precision %.3f"
                        % (head, r["min_confidence"], r["coverage"], r["precision"]))
        ax.plot([r["coverage"]], [r["precision"]], marker="o", markersize=9, fillstyle="none",
                color=line.get_color())
    finish_unit_plot(fig, ax, "coverage (share of vehicles accepted)", "precision on the accepted vehicles",
                     "Reject option over thresholds 0..1 (circle: the threshold in force)\n%s" % title_model, 8,
                     os.path.join(out, "reject.png"))


if __name__ == "__main__":
    sys.exit(main())
