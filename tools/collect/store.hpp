// avc-collect's SQLite store (docs/fleet.md, "Collector"): one row per event, unique on
// (site, lane, seq) so that the duplicates of at-least-once delivery are dropped by the
// database itself. Batch commit: the collector opens a transaction (begin_batch) for the
// messages it read, inserts them, and commits them once (commit_batch, WAL) before their
// PUBACKs go out; outside a batch each insert is its own transaction.
#pragma once
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

struct sqlite3;
struct sqlite3_stmt;

namespace avc_collect {

class Store {
 public:
  enum class Result { Inserted, Duplicate, BadPayload, DbError };

  Store() = default;
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  /// Opens (creates) the database and its schema. `sync_full`: PRAGMA synchronous=FULL (a
  /// committed row survives a power loss), else NORMAL (it survives a crash of the process).
  /// @return "" or why not.
  std::string open(const std::string& path, bool sync_full = true);
  /// Stores one event (`payload`: the event's JSON line) received on avc/<site>/<lane>/events.
  Result insert_event(std::string_view site, std::string_view lane, std::string_view payload, double received_utc_s);
  /// Keeps the lane's last status message (retained avc/<site>/<lane>/status).
  Result upsert_status(std::string_view site, std::string_view lane, std::string_view payload, double received_utc_s);
  /// Opens a transaction for a batch of inserts. @return false (last_error()) on a DB error.
  bool begin_batch();
  /// Commits the batch: from here on (synchronous=FULL: through a power loss) its rows are
  /// stored. @return false (last_error()): none of the batch may be acknowledged.
  bool commit_batch();
  /// Counts per site, lane, class and hour (UTC, of arrival at the collector), then totals per
  /// lane with the seq range and the seqs missing in it.
  std::string print_counts(std::FILE* out);
  /// Every event as CSV, in (site, lane, seq) order.
  std::string export_csv(std::FILE* out);
  /// Row count (tests, the collector's stats).
  std::int64_t count_events();

  const std::string& last_error() const { return error_; }

 private:
  std::string exec(const char* sql);
  Result step(sqlite3_stmt* s);
  sqlite3* db_ = nullptr;
  sqlite3_stmt* insert_ = nullptr;
  sqlite3_stmt* status_ = nullptr;
  std::string error_;
};

/// Splits avc/<site>/<lane>/<kind>. @return false if the topic is not of that form.
bool split_topic(std::string_view topic, std::string_view* site, std::string_view* lane, std::string_view* kind);

}  // namespace avc_collect
