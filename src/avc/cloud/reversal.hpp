// A vehicle that enters the scan plane, stops and backs out (docs/cloud.md, "The lane's hard
// cases"): the laser sees its front twice, going in and coming out, and no event should bill
// it as a pass. The cue in the range image: a stop (at least min_stop_scans consecutive rows
// that each differ from the one stop_lag_scans before in at most max_changed_fraction of their foreground
// beams by more than change_m), and after it the same cross-sections as before it, in the
// reverse order. Each of up to `probes` rows after the stop is matched with the nearest of up to
// `refs` rows before it (mean range difference over the beams foreground in either row, a
// beam foreground in only one costs 1 m); the vehicle reversed when the matches are close
// (mean distance at most max_match_m) and their order runs backwards (rank correlation of the
// probes' order and their matches' order at most max_rank_correlation). A vehicle that stops
// at a barrier and drives on shows new cross-sections after the stop (its rear), whose matches
// are far or in no order. Runs once per vehicle with a stop; portable, no allocation.
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>

namespace avc::cloud {

struct ReversalConfig {
  bool enabled = true;
  std::uint16_t min_stop_scans = 20;   ///< rows standing still (0.53 s at 37.5 Hz) that make a stop
  std::uint16_t stop_lag_scans = 8;    ///< a row stands still compared with the row this many before it
  float change_m = 0.05f;              ///< a beam moved when its range changed more than this (m)
  float max_changed_fraction = 0.15f;  ///< a row stands still with at most this share of beams moved
  std::uint16_t min_side_rows = 4;     ///< rows needed before and after the stop
  std::uint16_t probes = 24;           ///< rows after the stop that are matched (evenly spaced)
  std::uint16_t refs = 64;             ///< rows before the stop they are matched against
  float max_match_m = 0.25f;           ///< mean distance of a probe to its match, at most (m)
  float max_rank_correlation = -0.8f;  ///< the matches run backwards: correlation at most this
};

/// The verdict, with its figures (diagnostics, tests).
struct ReversalResult {
  bool reversed = false;
  bool stopped = false;          ///< a stop of min_stop_scans rows was found
  std::uint32_t stop_first = 0;  ///< its first and last rows
  std::uint32_t stop_last = 0;
  float match_m = 0.f;           ///< mean probe-to-match distance (m)
  float rank_correlation = 0.f;  ///< Spearman-like correlation (Pearson on the indices)
};

/// `row(s)` returns row s's decoded ranges (NaN = none), `background` the per-beam background
/// when the vehicle opened, `fg_threshold_m` the foreground threshold. Rows are decoded on
/// demand; `row` may reuse one buffer for every call but the last two (it is asked for at most
/// two rows at a time: a ring of two suffices).
template <class RowFn>
ReversalResult detect_reversal(const ReversalConfig& cfg, std::size_t rows, std::span<const float> background,
                               float fg_threshold_m, RowFn&& row);

/// Distance between two rows (mean over the beams foreground in either; 1 m for a beam
/// foreground in one only) and the share of their foreground beams that moved by change_m.
struct RowDistance {
  float mean_m = 0.f;
  float moved_fraction = 0.f;
  std::uint32_t n = 0;  ///< beams foreground in either
};
RowDistance row_distance(std::span<const float> a, std::span<const float> b, std::span<const float> background,
                         float fg_threshold_m, float change_m);

/// Verdict from the matches: probe k (in order) matched ref index m[k] at distance d[k].
ReversalResult judge_reversal(const ReversalConfig& cfg, std::span<const std::uint32_t> match,
                              std::span<const float> dist);

template <class RowFn>
ReversalResult detect_reversal(const ReversalConfig& cfg, std::size_t rows, std::span<const float> background,
                               float fg_threshold_m, RowFn&& row) {
  ReversalResult none;
  if (!cfg.enabled || rows < 2u * cfg.min_side_rows + cfg.min_stop_scans) return none;
  // The longest stop.
  std::size_t best_a = 0, best_len = 0, run_a = 0, run = 0;
  const std::size_t lag = std::max<std::size_t>(1, cfg.stop_lag_scans);
  for (std::size_t s = lag; s < rows; ++s) {
    const RowDistance d = row_distance(row(s - lag), row(s), background, fg_threshold_m, cfg.change_m);
    const bool still = d.n > 0 && d.moved_fraction <= cfg.max_changed_fraction;
    if (still) {
      if (run == 0) run_a = s - lag;
      ++run;
      if (run > best_len) {
        best_len = run;
        best_a = run_a;
      }
    } else {
      run = 0;
    }
  }
  if (best_len < cfg.min_stop_scans) return none;
  const std::size_t first = best_a, last = best_a + best_len + lag - 1;
  ReversalResult r;
  r.stopped = true;
  r.stop_first = static_cast<std::uint32_t>(first);
  r.stop_last = static_cast<std::uint32_t>(last);
  const std::size_t n_before = first, n_after = rows - 1 - last;
  if (n_before < cfg.min_side_rows || n_after < cfg.min_side_rows) return r;
  constexpr std::size_t kMaxProbes = 64;
  std::uint32_t match[kMaxProbes];
  float dist[kMaxProbes];
  const std::size_t probes = std::min<std::size_t>({cfg.probes, kMaxProbes, n_after});
  const std::size_t refs = std::min<std::size_t>(cfg.refs, n_before);
  for (std::size_t k = 0; k < probes; ++k) {
    const std::size_t ps = last + 1 + (k * n_after) / probes;
    float best = 1e9f;
    std::uint32_t at = 0;
    for (std::size_t j = 0; j < refs; ++j) {
      const std::size_t rs = (j * n_before) / refs;
      const RowDistance d = row_distance(row(ps), row(rs), background, fg_threshold_m, cfg.change_m);
      if (d.n > 0 && d.mean_m < best) {
        best = d.mean_m;
        at = static_cast<std::uint32_t>(rs);
      }
    }
    match[k] = at;
    dist[k] = best;
  }
  const ReversalResult j = judge_reversal(cfg, {match, probes}, {dist, probes});
  r.reversed = j.reversed;
  r.match_m = j.match_m;
  r.rank_correlation = j.rank_correlation;
  return r;
}

}  // namespace avc::cloud
