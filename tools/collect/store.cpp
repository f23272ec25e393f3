#include "store.hpp"

#include <sqlite3.h>

#include <cstring>

#include <nlohmann/json.hpp>

namespace avc_collect {
namespace {

// The schema (docs/fleet.md documents it; keep both in step).
constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS events (
  site           TEXT    NOT NULL,
  lane           TEXT    NOT NULL,
  seq            INTEGER NOT NULL,  -- the lane's event sequence number
  vehicle_id     INTEGER,           -- the event's id (per avcd run)
  class          TEXT    NOT NULL,
  best_guess     TEXT,
  confidence     REAL,
  speed_mps      REAL,
  length_m       REAL,
  width_m        REAL,
  height_m       REAL,
  t_end_s        REAL,              -- recording clock of the gateway
  received_utc_s REAL    NOT NULL,  -- wall clock when the collector stored it
  model_id       TEXT,
  payload        TEXT    NOT NULL,  -- the event's JSON line as sent
  UNIQUE (site, lane, seq)
);
CREATE INDEX IF NOT EXISTS events_by_time ON events (received_utc_s);
CREATE INDEX IF NOT EXISTS events_by_lane_class ON events (site, lane, class, received_utc_s);
CREATE TABLE IF NOT EXISTS lane_status (
  site TEXT NOT NULL, lane TEXT NOT NULL, online INTEGER, payload TEXT NOT NULL,
  received_utc_s REAL NOT NULL, PRIMARY KEY (site, lane)
);
)sql";

void bind_text(sqlite3_stmt* st, int i, std::string_view s) {
  sqlite3_bind_text(st, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT);
}

void bind_json_real(sqlite3_stmt* st, int i, const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it != j.end() && it->is_number())
    sqlite3_bind_double(st, i, it->get<double>());
  else
    sqlite3_bind_null(st, i);
}

void bind_json_text(sqlite3_stmt* st, int i, const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it != j.end() && it->is_string())
    bind_text(st, i, it->get_ref<const std::string&>());
  else
    sqlite3_bind_null(st, i);
}

/// The statement reset, with the topic's site and lane as parameters 1 and 2.
sqlite3_stmt* begin(sqlite3_stmt* s, std::string_view site, std::string_view lane) {
  sqlite3_reset(s);
  bind_text(s, 1, site);
  bind_text(s, 2, lane);
  return s;
}

/// A CSV field: quoted when it holds a comma, a quote or a newline.
void csv_field(std::FILE* out, const char* s) {
  if (s == nullptr) return;
  if (std::strpbrk(s, ",\"\n\r") == nullptr) {
    std::fputs(s, out);
    return;
  }
  std::fputc('"', out);
  for (; *s; ++s) {
    if (*s == '"') std::fputc('"', out);
    std::fputc(*s, out);
  }
  std::fputc('"', out);
}

}  // namespace

bool split_topic(std::string_view topic, std::string_view* site, std::string_view* lane, std::string_view* kind) {
  std::string_view parts[4];
  std::size_t n = 0, start = 0;
  for (std::size_t i = 0; i <= topic.size(); ++i) {
    if (i < topic.size() && topic[i] != '/') continue;
    if (n == 4) return false;
    parts[n++] = topic.substr(start, i - start);
    start = i + 1;
  }
  if (n != 4 || parts[0] != "avc" || parts[1].empty() || parts[2].empty()) return false;
  *site = parts[1];
  *lane = parts[2];
  *kind = parts[3];
  return true;
}

Store::~Store() {
  if (insert_) sqlite3_finalize(insert_);
  if (status_) sqlite3_finalize(status_);
  if (db_) sqlite3_close(db_);
}

std::string Store::exec(const char* sql) {
  char* msg = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &msg) == SQLITE_OK) return "";
  std::string err = msg ? msg : sqlite3_errmsg(db_);
  sqlite3_free(msg);
  return err;
}

std::string Store::open(const std::string& path, bool sync_full) {
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) != SQLITE_OK)
    return "database " + path + ": " + (db_ ? sqlite3_errmsg(db_) : "cannot open");
  sqlite3_busy_timeout(db_, 5000);  // a query or an export may read while the collector writes
  for (const char* sql :
       {"PRAGMA journal_mode=WAL;", sync_full ? "PRAGMA synchronous=FULL;" : "PRAGMA synchronous=NORMAL;", kSchema})
    if (std::string err = exec(sql); !err.empty()) return "database " + path + ": " + err;
  const char* ins =
      "INSERT OR IGNORE INTO events (site, lane, seq, vehicle_id, class, best_guess, confidence, speed_mps, length_m,"
      " width_m, height_m, t_end_s, received_utc_s, model_id, payload)"
      " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15)";
  const char* st =
      "INSERT INTO lane_status (site, lane, online, payload, received_utc_s) VALUES (?1, ?2, ?3, ?4, ?5)"
      " ON CONFLICT (site, lane) DO UPDATE SET online = excluded.online, payload = excluded.payload,"
      " received_utc_s = excluded.received_utc_s";
  if (sqlite3_prepare_v2(db_, ins, -1, &insert_, nullptr) != SQLITE_OK ||
      sqlite3_prepare_v2(db_, st, -1, &status_, nullptr) != SQLITE_OK)
    return "database " + path + ": " + sqlite3_errmsg(db_);
  return "";
}

Store::Result Store::insert_event(std::string_view site, std::string_view lane, std::string_view payload,
                                  double received_utc_s) {
  const auto j = nlohmann::json::parse(payload.begin(), payload.end(), nullptr, false);
  if (!j.is_object() || !j.contains("seq") || !j["seq"].is_number_unsigned() || j["seq"].get<std::uint64_t>() == 0 ||
      !j.contains("class") || !j["class"].is_string()) {
    error_ = "not an event (a JSON object with seq >= 1 and class)";
    return Result::BadPayload;
  }
  sqlite3_stmt* s = begin(insert_, site, lane);
  sqlite3_bind_int64(s, 3, static_cast<sqlite3_int64>(j["seq"].get<std::uint64_t>()));
  if (j.contains("id") && j["id"].is_number_unsigned())
    sqlite3_bind_int64(s, 4, static_cast<sqlite3_int64>(j["id"].get<std::uint64_t>()));
  else
    sqlite3_bind_null(s, 4);
  bind_json_text(s, 5, j, "class");
  bind_json_text(s, 6, j, "best_guess");
  bind_json_real(s, 7, j, "confidence");
  bind_json_real(s, 8, j, "speed_mps");
  bind_json_real(s, 9, j, "length_m");
  bind_json_real(s, 10, j, "width_m");
  bind_json_real(s, 11, j, "height_m");
  bind_json_real(s, 12, j, "t_end_s");
  sqlite3_bind_double(s, 13, received_utc_s);
  bind_json_text(s, 14, j, "model_id");
  bind_text(s, 15, payload);
  return step(s);
}

Store::Result Store::upsert_status(std::string_view site, std::string_view lane, std::string_view payload,
                                   double received_utc_s) {
  const auto j = nlohmann::json::parse(payload.begin(), payload.end(), nullptr, false);
  if (!j.is_object() || !j.contains("online") || !j["online"].is_boolean()) {
    error_ = "not a status message (a JSON object with online)";
    return Result::BadPayload;
  }
  sqlite3_stmt* s = begin(status_, site, lane);
  sqlite3_bind_int(s, 3, j["online"].get<bool>() ? 1 : 0);
  bind_text(s, 4, payload);
  sqlite3_bind_double(s, 5, received_utc_s);
  return step(s);
}

bool Store::begin_batch() {
  error_ = exec("BEGIN IMMEDIATE;");
  return error_.empty();
}

bool Store::commit_batch() {
  error_ = exec("COMMIT;");
  if (error_.empty()) return true;
  (void)exec("ROLLBACK;");
  return false;
}

Store::Result Store::step(sqlite3_stmt* s) {
  if (sqlite3_step(s) != SQLITE_DONE) {
    error_ = sqlite3_errmsg(db_);
    return Result::DbError;
  }
  return sqlite3_changes(db_) == 1 ? Result::Inserted : Result::Duplicate;
}

std::int64_t Store::count_events() {
  sqlite3_stmt* s = nullptr;
  std::int64_t n = -1;
  if (sqlite3_prepare_v2(db_, "SELECT COUNT(*) FROM events", -1, &s, nullptr) == SQLITE_OK &&
      sqlite3_step(s) == SQLITE_ROW)
    n = sqlite3_column_int64(s, 0);
  sqlite3_finalize(s);
  return n;
}

std::string Store::print_counts(std::FILE* out) {
  const char* by_hour =
      "SELECT site, lane, class, strftime('%Y-%m-%dT%H:00Z', received_utc_s, 'unixepoch') AS hour, COUNT(*)"
      " FROM events GROUP BY site, lane, class, hour ORDER BY site, lane, hour, class";
  const char* per_lane =
      "SELECT site, lane, COUNT(*), MIN(seq), MAX(seq), MAX(seq) - MIN(seq) + 1 - COUNT(*)"
      " FROM events GROUP BY site, lane ORDER BY site, lane";
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db_, by_hour, -1, &s, nullptr) != SQLITE_OK) return sqlite3_errmsg(db_);
  std::fprintf(out, "%-12s %-8s %-12s %-18s %8s\n", "site", "lane", "class", "hour_utc", "count");
  while (sqlite3_step(s) == SQLITE_ROW) {
    auto txt = [&](int i) {
      const unsigned char* t = sqlite3_column_text(s, i);
      return t ? reinterpret_cast<const char*>(t) : "-";
    };
    std::fprintf(out, "%-12s %-8s %-12s %-18s %8lld\n", txt(0), txt(1), txt(2), txt(3),
                 static_cast<long long>(sqlite3_column_int64(s, 4)));
  }
  sqlite3_finalize(s);
  if (sqlite3_prepare_v2(db_, per_lane, -1, &s, nullptr) != SQLITE_OK) return sqlite3_errmsg(db_);
  std::fprintf(out, "\n%-12s %-8s %8s %10s %10s %8s\n", "site", "lane", "events", "first_seq", "last_seq", "missing");
  while (sqlite3_step(s) == SQLITE_ROW)
    std::fprintf(
        out, "%-12s %-8s %8lld %10lld %10lld %8lld\n", reinterpret_cast<const char*>(sqlite3_column_text(s, 0)),
        reinterpret_cast<const char*>(sqlite3_column_text(s, 1)), static_cast<long long>(sqlite3_column_int64(s, 2)),
        static_cast<long long>(sqlite3_column_int64(s, 3)), static_cast<long long>(sqlite3_column_int64(s, 4)),
        static_cast<long long>(sqlite3_column_int64(s, 5)));
  sqlite3_finalize(s);
  return "";
}

std::string Store::export_csv(std::FILE* out) {
  const char* q =
      "SELECT site, lane, seq, vehicle_id, class, best_guess, confidence, speed_mps, length_m, width_m, height_m,"
      " t_end_s, received_utc_s, model_id FROM events ORDER BY site, lane, seq";
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db_, q, -1, &s, nullptr) != SQLITE_OK) return sqlite3_errmsg(db_);
  const int n = sqlite3_column_count(s);
  for (int i = 0; i < n; ++i) std::fprintf(out, "%s%s", i ? "," : "", sqlite3_column_name(s, i));
  std::fputc('\n', out);
  while (sqlite3_step(s) == SQLITE_ROW) {
    for (int i = 0; i < n; ++i) {
      if (i) std::fputc(',', out);
      if (sqlite3_column_type(s, i) != SQLITE_NULL)
        csv_field(out, reinterpret_cast<const char*>(sqlite3_column_text(s, i)));
    }
    std::fputc('\n', out);
  }
  sqlite3_finalize(s);
  return "";
}

}  // namespace avc_collect
