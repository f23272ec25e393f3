// The LMS200 emulator against a raw client (hand-made telegrams over the termios backend):
// ACK then reply after a pause, NAK on a bad CRC, silence on a wrong address, 92h for unknown
// commands, configuration only in installation mode, baud switch after the reply and bytes at
// the wrong rate ignored, a new session back at 9600 Bd, a request interrupting a scan,
// interlaced partial scans, reset, the empty-lane geometry, the fault spec and the CLI.
// Oracles: the telegram listing's rules (TL §4.3, §7) and the geometry's closed forms.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "avc/lms200/stream_decoder.hpp"
#include "avc/lms200/telegram.hpp"
#include "hal/clock.hpp"
#include "hal/recording_file.hpp"
#include "hal/serial_port.hpp"
#include "lms200_emulator.hpp"
#include "scan_source.hpp"
#include "sim_commands.hpp"

namespace {

using avc::Status;
namespace hal = avc::hal;
namespace lms = avc::lms200;
using hal::kNsPerMs;
using hal::monotonic_ns;

std::vector<std::uint8_t> frame(std::size_t (*enc)(std::span<std::uint8_t>)) {
  std::vector<std::uint8_t> f(64);
  f.resize(enc(f));
  return f;
}
std::vector<std::uint8_t> mode_frame(lms::Mode m) {
  std::vector<std::uint8_t> f(64);
  f.resize(lms::encode_set_mode(f, m));
  return f;
}

/// A client that records raw bytes with their receive times and decodes them.
struct RawClient {
  struct Ev {
    lms::DecoderEventKind kind;
    std::uint8_t cmd;
    std::vector<std::uint8_t> data;
    std::int64_t t_ns;
  };
  std::unique_ptr<hal::SerialPort> port;
  lms::StreamDecoder dec;
  std::vector<Ev> ev;
  std::vector<std::pair<std::int64_t, std::uint8_t>> raw;

  explicit RawClient(const std::string& path) : port(hal::make_termios_port(path)) {}
  Status open(std::uint32_t baud) { return port->open(baud); }
  void send(const std::vector<std::uint8_t>& f) { ASSERT_EQ(port->write(f, 100), Status::Ok) << port->last_error(); }
  void pump(int ms) {
    const std::int64_t end = monotonic_ns() + ms * kNsPerMs;
    std::array<std::uint8_t, 1024> buf{};
    while (monotonic_ns() < end) {
      hal::ReadResult rr;
      const Status s = port->read(buf, 5, &rr);
      if (s != Status::Ok) continue;
      for (std::size_t i = 0; i < rr.n; ++i) raw.emplace_back(rr.t_ns, buf[i]);
      dec.push({buf.data(), rr.n}, [&](const lms::DecoderEvent& e) {
        Ev x{e.kind, e.frame.command, {}, rr.t_ns};
        if (e.kind == lms::DecoderEventKind::Telegram) x.data.assign(e.frame.data.begin(), e.frame.data.end());
        ev.push_back(std::move(x));
      });
    }
  }
  /// Pumps until `n` events arrived or `ms` passed.
  bool wait_events(std::size_t n, int ms) {
    const std::int64_t end = monotonic_ns() + ms * kNsPerMs;
    while (ev.size() < n && monotonic_ns() < end) pump(5);
    return ev.size() >= n;
  }
  void clear() {
    ev.clear();
    raw.clear();
  }
};

class EmulatorProtocol : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/avc_emu_XXXXXX";
    const char* d = ::mkdtemp(tmpl);
    dir_ = d ? d : "/tmp";
    link_ = dir_ + "/lms200";
  }
  void TearDown() override {
    if (emu_) emu_->stop();
    std::string cmd = "rm -rf '" + dir_ + "'";
    (void)std::system(cmd.c_str());
  }
  void start(avc::sim::EmulatorConfig cfg = {}) {
    cfg.link_path = link_;
    emu_ = std::make_unique<avc::sim::Lms200Emulator>(cfg);
    std::string err;
    ASSERT_TRUE(emu_->start(&err)) << err;
  }
  std::string dir_, link_;
  std::unique_ptr<avc::sim::Lms200Emulator> emu_;
};

TEST_F(EmulatorProtocol, AckThenReplyAfterAPauseAtWireSpeed) {
  start();
  RawClient c(link_);
  ASSERT_EQ(c.open(9600), Status::Ok);
  const std::int64_t t_send = monotonic_ns();
  c.send(frame(lms::encode_status_request));
  ASSERT_TRUE(c.wait_events(2, 1500));
  ASSERT_EQ(c.ev[0].kind, lms::DecoderEventKind::Ack);
  ASSERT_EQ(c.ev[1].kind, lms::DecoderEventKind::Telegram);
  ASSERT_EQ(c.ev[1].cmd, 0xB1);
  // ACK within 60 ms (TL §4.3); the reply's first byte follows after a pause of a few ms.
  ASSERT_GE(c.raw.size(), 2u);
  EXPECT_EQ(c.raw[0].second, lms::kAck);
  EXPECT_LT(c.raw[0].first - t_send, 60 * kNsPerMs);
  EXPECT_GE(c.raw[1].first, c.raw[0].first);
  // The pause as the emulator wrote it (client-side times carry scheduling jitter).
  EXPECT_GE(emu_->stats().min_reply_pause_ns, 5 * kNsPerMs);
  // 158 bytes of B1 at 9600 Bd take 164.6 ms on the wire (10 bits per byte).
  EXPECT_GE(c.ev[1].t_ns - c.raw[1].first, 140 * kNsPerMs);
  lms::Frame f;
  f.address = 0x80;
  f.command = 0xB1;
  f.data = c.ev[1].data;
  f.has_status = true;
  lms::StatusReply st;
  ASSERT_EQ(lms::decode_status_reply(f, &st), Status::Ok);
  EXPECT_EQ(st.baud, 9600u);
  EXPECT_EQ(st.operating_mode, 0x25);  // power-on: values on request
  EXPECT_EQ(st.angle_deg, 180);
  EXPECT_EQ(st.resolution_cdeg, 50);
  EXPECT_EQ(st.units, 1);
  EXPECT_STREQ(st.software_version.data(), "V02.10 ");
  const auto es = emu_->stats();
  EXPECT_EQ(es.acks_sent, 1u);
  EXPECT_EQ(es.sessions, 1u);
}

TEST_F(EmulatorProtocol, BadCrcGetsNakOnlyAndWrongAddressNothing) {
  start();
  RawClient c(link_);
  ASSERT_EQ(c.open(9600), Status::Ok);
  auto bad = frame(lms::encode_status_request);
  bad.back() ^= 0x01;
  c.send(bad);
  c.pump(250);
  ASSERT_EQ(c.raw.size(), 1u);
  EXPECT_EQ(c.raw[0].second, lms::kNak);
  c.clear();
  std::vector<std::uint8_t> other(64);
  other.resize(lms::encode_frame(other, 0x05, 0x31, {}, lms::Direction::FromHost));
  c.send(other);
  c.pump(250);
  EXPECT_TRUE(c.raw.empty());
  const auto es = emu_->stats();
  EXPECT_EQ(es.bad_crc, 1u);
  EXPECT_EQ(es.wrong_address, 1u);
  EXPECT_EQ(es.naks_sent, 1u);
  EXPECT_EQ(es.acks_sent, 0u);
}

TEST_F(EmulatorProtocol, AGapOver6msInsideATelegramVoidsIt) {
  start();
  RawClient c(link_);
  ASSERT_EQ(c.open(9600), Status::Ok);
  const auto f = frame(lms::encode_status_request);
  const std::vector<std::uint8_t> head(f.begin(), f.begin() + 3), tail(f.begin() + 3, f.end());
  c.send(head);
  // TL §4.3: more than 6 ms between two bytes of one telegram (200 ms: robust on a loaded host,
  // since the emulator counts only the time it waited idle as line silence).
  hal::sleep_ns(200 * kNsPerMs);
  c.send(tail);
  c.pump(300);
  EXPECT_TRUE(c.raw.empty());
  EXPECT_EQ(emu_->stats().host_gap_timeouts, 1u);
  c.send(f);  // in one piece it is answered
  ASSERT_TRUE(c.wait_events(2, 1000));
  EXPECT_EQ(c.ev[1].cmd, 0xB1);
}

TEST_F(EmulatorProtocol, UnknownCommandGets92h) {
  start();
  RawClient c(link_);
  ASSERT_EQ(c.open(9600), Status::Ok);
  std::vector<std::uint8_t> f(64);
  f.resize(lms::encode_frame(f, 0x00, 0x55, {}, lms::Direction::FromHost));
  c.send(f);
  ASSERT_TRUE(c.wait_events(2, 1000));
  EXPECT_EQ(c.ev[0].kind, lms::DecoderEventKind::Ack);
  EXPECT_EQ(c.ev[1].cmd, 0x92);
  EXPECT_EQ(emu_->stats().unknown_commands, 1u);
}

TEST_F(EmulatorProtocol, ConfigurationOnlyInInstallationMode) {
  start();
  RawClient c(link_);
  ASSERT_EQ(c.open(9600), Status::Ok);
  lms::ConfigBlock cfg = lms::ConfigBlock::factory_default();
  cfg.set_units(lms::Units::Cm);
  std::vector<std::uint8_t> w(64);
  w.resize(lms::encode_write_config(w, cfg));
  c.send(w);
  ASSERT_TRUE(c.wait_events(2, 1500));
  ASSERT_EQ(c.ev[1].cmd, 0xF7);
  EXPECT_EQ(c.ev[1].data[0], 0x00);  // refused: not in installation mode
  c.clear();
  std::vector<std::uint8_t> pw(64);
  pw.resize(lms::encode_install_mode(pw, "WRONG_PW"));
  c.send(pw);
  ASSERT_TRUE(c.wait_events(2, 1000));
  ASSERT_EQ(c.ev[1].cmd, 0xA0);
  EXPECT_EQ(c.ev[1].data[0], 0x01);  // wrong password
  c.clear();
  pw.resize(64);
  pw.resize(lms::encode_install_mode(pw));
  c.send(pw);
  ASSERT_TRUE(c.wait_events(2, 1000));
  EXPECT_EQ(c.ev[1].data[0], 0x00);
  c.clear();
  c.send(w);
  ASSERT_TRUE(c.wait_events(2, 1500));
  ASSERT_EQ(c.ev[1].cmd, 0xF7);
  EXPECT_EQ(c.ev[1].data[0], 0x01);  // accepted
  c.clear();
  c.send(frame(lms::encode_read_config));
  ASSERT_TRUE(c.wait_events(2, 1500));
  ASSERT_EQ(c.ev[1].cmd, 0xF4);
  ASSERT_EQ(c.ev[1].data.size(), lms::kConfigBytes);
  EXPECT_EQ(c.ev[1].data[6], 0x00);  // cm now
  const auto es = emu_->stats();
  EXPECT_EQ(es.config_refused, 1u);
  EXPECT_EQ(es.config_writes, 1u);
}

TEST_F(EmulatorProtocol, BaudSwitchAfterReplyWrongRateIgnoredNewSessionAt9600) {
  start();
  {
    RawClient c(link_);
    ASSERT_EQ(c.open(9600), Status::Ok);
    std::vector<std::uint8_t> b(64);
    b.resize(lms::encode_set_baud(b, lms::Baud::B38400));
    c.send(b);
    ASSERT_TRUE(c.wait_events(2, 1000));
    ASSERT_EQ(c.ev[1].cmd, 0xA0);  // the reply came at the old rate
    c.clear();
    c.pump(30);
    EXPECT_EQ(emu_->stats().baud, 38400u);
    c.send(frame(lms::encode_status_request));  // still at 9600: garbage for the device
    c.pump(300);
    EXPECT_TRUE(c.ev.empty());
    EXPECT_GT(emu_->stats().wrong_baud_bytes, 0u);
    ASSERT_EQ(c.port->set_baud(38400), Status::Ok);
    c.send(frame(lms::encode_status_request));
    ASSERT_TRUE(c.wait_events(2, 1000));
    ASSERT_EQ(c.ev[1].cmd, 0xB1);
    EXPECT_EQ(c.ev[1].data[115] | (c.ev[1].data[116] << 8), 0x8019);  // baud word: 38400
  }                                                                   // the client closes the line
  RawClient c2(link_);
  ASSERT_EQ(c2.open(9600), Status::Ok);
  c2.send(frame(lms::encode_status_request));
  ASSERT_TRUE(c2.wait_events(2, 1500)) << "a new session starts at 9600 Bd";
  EXPECT_EQ(c2.ev[1].cmd, 0xB1);
  const auto es = emu_->stats();
  EXPECT_EQ(es.sessions, 2u);
  EXPECT_EQ(es.baud, 9600u);
}

TEST_F(EmulatorProtocol, KeepBaudAcrossSessionsWhenAsked) {
  avc::sim::EmulatorConfig cfg;
  cfg.power_on_baud = 19200;
  cfg.reset_baud_on_new_session = false;
  start(cfg);
  for (int session = 0; session < 2; ++session) {
    RawClient c(link_);
    ASSERT_EQ(c.open(9600), Status::Ok);
    c.send(frame(lms::encode_status_request));
    c.pump(200);
    EXPECT_TRUE(c.ev.empty()) << "session " << session;
    ASSERT_EQ(c.port->set_baud(19200), Status::Ok);
    c.send(frame(lms::encode_status_request));
    ASSERT_TRUE(c.wait_events(2, 1000)) << "session " << session;
  }
  EXPECT_EQ(emu_->stats().sessions, 2u);
}

TEST_F(EmulatorProtocol, RequestInterruptsAScanInProgress) {
  start();
  RawClient c(link_);
  ASSERT_EQ(c.open(9600), Status::Ok);
  c.send(mode_frame(lms::Mode::ContinuousAll));
  ASSERT_TRUE(c.wait_events(2, 1000));
  ASSERT_EQ(c.ev[1].cmd, 0xA0);
  // Wait until a B0 is on its way (732 bytes take 762 ms at 9600 Bd), then stop it.
  const std::size_t mark = c.raw.size();
  for (int i = 0; i < 100 && c.raw.size() < mark + 30; ++i) c.pump(10);
  ASSERT_GE(c.raw.size(), mark + 30);
  const std::size_t before = c.raw.size();
  const std::int64_t t_send = monotonic_ns();
  c.send(mode_frame(lms::Mode::RequestOnly));
  c.pump(400);
  // Find "06" then the A0 reply "02 80 03 00 A0 00" after the send.
  bool found = false;
  for (std::size_t i = before; i + 6 < c.raw.size(); ++i) {
    if (c.raw[i].second == lms::kAck && c.raw[i + 1].second == 0x02 && c.raw[i + 2].second == 0x80 &&
        c.raw[i + 5].second == 0xA0) {
      found = true;
      EXPECT_LT(c.raw[i].first - t_send, 60 * kNsPerMs);  // ACK within 60 ms, not after the scan
      break;
    }
  }
  EXPECT_TRUE(found);
  EXPECT_GE(emu_->stats().scans_interrupted, 1u);
  EXPECT_EQ(emu_->stats().mode, 0x25);
}

TEST_F(EmulatorProtocol, InterlacedPartialScansAt500k) {
  start();
  RawClient c(link_);
  ASSERT_EQ(c.open(9600), Status::Ok);
  std::vector<std::uint8_t> b(64);
  b.resize(lms::encode_set_baud(b, lms::Baud::B500000));
  c.send(b);
  ASSERT_TRUE(c.wait_events(2, 1000));
  c.pump(20);
  ASSERT_EQ(c.port->set_baud(500000), Status::Ok);
  c.clear();
  c.send(mode_frame(lms::Mode::ContinuousPartial));
  c.pump(400);
  std::vector<lms::Scan> scans;
  for (const auto& e : c.ev) {
    if (e.kind != lms::DecoderEventKind::Telegram || e.cmd != 0xB0) continue;
    lms::Frame f;
    f.address = 0x80;
    f.command = 0xB0;
    f.data = e.data;
    f.has_status = true;
    lms::Scan s;
    ASSERT_EQ(lms::decode_scan(f, &s), Status::Ok);
    scans.push_back(s);
  }
  // One partial scan per rotation (75 Hz): ~30 in 400 ms; x.00 has 181 values, x.50 has 180.
  ASSERT_GE(scans.size(), 20u);
  for (const auto& s : scans) {
    EXPECT_TRUE(s.partial);
    EXPECT_TRUE(s.partial_index == 0 || s.partial_index == 2);
    EXPECT_EQ(s.n_values, s.partial_index == 0 ? 181 : 180);
  }
  // Rotations alternate x.00 / x.50; a repeat can only come from a scan the line had no room for.
  std::uint64_t repeats = 0;
  for (std::size_t i = 1; i < scans.size(); ++i) repeats += scans[i].partial_index == scans[i - 1].partial_index;
  EXPECT_LE(repeats, emu_->stats().scans_skipped);
  EXPECT_LT(repeats, scans.size() / 4);
}

TEST_F(EmulatorProtocol, ResetAnswers91ThenPowerOn90At9600) {
  start();
  RawClient c(link_);
  ASSERT_EQ(c.open(9600), Status::Ok);
  c.send(frame(lms::encode_reset));
  ASSERT_TRUE(c.wait_events(3, 2000));
  EXPECT_EQ(c.ev[0].kind, lms::DecoderEventKind::Ack);
  EXPECT_EQ(c.ev[1].cmd, 0x91);
  EXPECT_EQ(c.ev[2].cmd, 0x90);
  EXPECT_GE(c.ev[2].t_ns - c.ev[1].t_ns, 150 * kNsPerMs);
}

TEST_F(EmulatorProtocol, OneScanOnRequestShowsTheEmptyLane) {
  avc::sim::EmulatorConfig cfg;
  cfg.lane.noise_mm = 0.0;
  start(cfg);
  RawClient c(link_);
  ASSERT_EQ(c.open(9600), Status::Ok);
  c.send(frame(lms::encode_request_scan));
  ASSERT_TRUE(c.wait_events(2, 2000));
  ASSERT_EQ(c.ev[1].cmd, 0xB0);
  lms::Frame f;
  f.address = 0x80;
  f.command = 0xB0;
  f.data = c.ev[1].data;
  f.has_status = true;
  lms::Scan s;
  ASSERT_EQ(lms::decode_scan(f, &s), Status::Ok);
  ASSERT_EQ(s.n_values, 361);
  EXPECT_EQ(s.units, lms::Units::Mm);
  const avc::sim::EmptyLane lane;
  for (std::uint16_t i = 0; i < s.n_values; ++i) {
    const double th = i * 0.5;
    const double r = lane.range_mm(th);
    const std::uint16_t want = r < 0 ? 0x1FFF : (r >= 8183.0 ? 0x1FF7 : static_cast<std::uint16_t>(std::lround(r)));
    EXPECT_EQ(s.raw[i], want) << "ray " << i << " at " << th << " deg";
  }
  EXPECT_EQ(s.raw[180], 2600);  // 90 deg, straight down onto the footway
  EXPECT_EQ(s.raw[90], 3889);   // 45 deg onto the road: 2.75 m * sqrt(2)
  EXPECT_EQ(s.raw[0], 0x1FFF);  // horizontal: no return
  EXPECT_EQ(s.raw[360], 0x1FFF);
  EXPECT_EQ(s.raw[10], 0x1FF7);  // 5 deg: the far footway lies beyond the 8 m range
}

TEST(EmptyLane, ClosedFormRanges) {
  // Default mount (scanner_geometry.hpp): 0 deg across the lane, 90 deg down, 180 deg away.
  // Footway under the scanner up to y = 0.6 m (0.15 m high), road to y = 4.5 m, then footway.
  const avc::sim::EmptyLane lane;
  const double d2r = 3.14159265358979323846 / 180.0;
  auto s = [&](double deg) { return std::sin(deg * d2r); };
  auto c = [&](double deg) { return std::cos(deg * d2r); };
  EXPECT_NEAR(lane.range_mm(90.0), 2600.0, 1e-6);                   // down onto the footway
  EXPECT_NEAR(lane.range_mm(120.0), 2600.0 / s(120.0), 1e-6);       // footway behind the kerb
  EXPECT_NEAR(lane.range_mm(80.0), 2600.0 / s(80.0), 1e-6);         // y = 0.46 m: still footway
  EXPECT_NEAR(lane.range_mm(75.0), 2750.0 / s(75.0), 1e-6);         // y = 0.74 m: the road
  EXPECT_NEAR(lane.range_mm(45.0), 2750.0 * std::sqrt(2.0), 1e-6);  // y = 2.75 m: the road
  EXPECT_NEAR(lane.range_mm(31.0), 4500.0 / c(31.0), 1e-6);         // far kerb face (z = 0.05 m)
  EXPECT_NEAR(lane.range_mm(30.0), 2600.0 / s(30.0), 1e-6);         // just over it: far footway
  EXPECT_GT(lane.range_mm(5.0), 8183.0);                            // beyond the 8 m range
  EXPECT_LT(lane.range_mm(0.0), 0.0);                               // horizontal: no ground
  EXPECT_LT(lane.range_mm(180.0), 0.0);
  avc::sim::EmptyLane rolled = lane;
  rolled.roll_deg = 20.0;  // beam theta now points where theta - 20 did: 10 deg is above the horizon
  EXPECT_LT(rolled.range_mm(10.0), 0.0);
  EXPECT_NEAR(rolled.range_mm(110.0), lane.range_mm(90.0), 1e-6);
}

TEST(ScanSource, LoopsAtTheEndUnlessToldToPlayOnce) {
  // A recording of three B0 scans 26.67 ms apart (one scan of 361 values per two rotations).
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / ("avc_scan_source_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  constexpr std::int64_t kOrigin = 1'000'000'000, kStepNs = 26'666'667;
  {
    hal::RecordingWriter w;
    ASSERT_EQ(w.open((dir / "serial.avcrec").string(), 500000, {}, kOrigin), Status::Ok);
    for (int i = 0; i < 3; ++i) {
      lms::Scan scan;
      scan.n_values = 361;
      for (std::uint16_t k = 0; k < scan.n_values; ++k) scan.raw[k] = static_cast<std::uint16_t>(1000 + i);
      std::vector<std::uint8_t> bytes(lms::kMaxFrameBytes + 2);
      bytes.resize(lms::encode_scan(bytes, scan));
      ASSERT_EQ(w.append(kOrigin + i * kStepNs, avc::rec::ChunkKind::DeviceToHost, bytes), Status::Ok);
    }
    ASSERT_EQ(w.close(), Status::Ok);
  }
  for (const bool loop : {true, false}) {
    std::string err;
    const auto src = avc::sim::ScanSource::open(dir.string(), &err, loop);
    ASSERT_TRUE(src) << err;
    EXPECT_EQ(src->scans_in_file(), 3u);
    std::vector<std::int64_t> t;
    lms::Scan s;
    std::int64_t t_rel = 0;
    while (t.size() < 8 && src->next(&s, &t_rel)) {
      EXPECT_EQ(s.raw[0], 1000 + t.size() % 3) << "scans in recorded order, from the start again after a loop";
      t.push_back(t_rel);
    }
    if (loop) {
      ASSERT_EQ(t.size(), 8u) << "the default source loops";
      EXPECT_EQ(t[3], src->loop_period_ns()) << "the second loop's first scan: one period after the first's";
      EXPECT_EQ(t[7] - t[4], t[3] - t[0]);
    } else {
      EXPECT_EQ(t.size(), 3u) << "--once: the recording's three scans, then no more";
      EXPECT_FALSE(src->next(&s, &t_rel)) << "and it stays at its end";
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(FaultSpec, ParsesItemsAndNamesBadOnes) {
  avc::sim::FaultSpec f;
  std::string err;
  ASSERT_EQ(avc::sim::parse_fault_spec("ber=1e-5,drop=0.001,truncate=0.1,nak=0.05,naks=3,stall=2:1.5,stall=10s:500ms,"
                                       "disconnect=5,disconnect=8:0.5,seed=99",
                                       &f, &err),
            Status::Ok)
      << err;
  EXPECT_DOUBLE_EQ(f.bit_error_rate, 1e-5);
  EXPECT_DOUBLE_EQ(f.drop_rate, 0.001);
  EXPECT_DOUBLE_EQ(f.truncate_rate, 0.1);
  EXPECT_DOUBLE_EQ(f.nak_rate, 0.05);
  EXPECT_EQ(f.nak_first, 3);
  ASSERT_EQ(f.stalls.size(), 2u);
  EXPECT_DOUBLE_EQ(f.stalls[1].at_s, 10.0);
  EXPECT_DOUBLE_EQ(f.stalls[1].dur_s, 0.5);
  ASSERT_EQ(f.disconnects.size(), 2u);
  EXPECT_DOUBLE_EQ(f.disconnects[0].dur_s, 0.2);  // default downtime
  EXPECT_EQ(f.seed, 99u);
  for (const char* bad : {"ber=2", "stall=3", "wobble=1", "drop", "naks=1.5", "disconnect=-1"}) {
    EXPECT_EQ(avc::sim::parse_fault_spec(bad, &f, &err), Status::InvalidArgument) << bad;
    EXPECT_NE(err.find(std::string(bad).substr(0, 4)), std::string::npos) << err;
  }
}

TEST_F(EmulatorProtocol, ScheduledDisconnectRecreatesThePtyAtTheSameLink) {
  avc::sim::EmulatorConfig cfg;
  ASSERT_EQ(avc::sim::parse_fault_spec("disconnect=0.2:0.2", &cfg.faults, nullptr), Status::Ok);
  start(cfg);
  RawClient c(link_);
  ASSERT_EQ(c.open(9600), Status::Ok);
  std::array<std::uint8_t, 16> buf{};
  hal::ReadResult rr;
  Status s = Status::Timeout;
  for (int i = 0; i < 100 && s != Status::Closed; ++i) s = c.port->read(buf, 10, &rr);
  EXPECT_EQ(s, Status::Closed);  // the line went away
  c.port->close();
  for (int i = 0; i < 100 && emu_->stats().ptys_created < 2; ++i) hal::sleep_ns(10 * kNsPerMs);
  ASSERT_EQ(emu_->stats().ptys_created, 2u);
  RawClient c2(link_);  // the same symlink leads to the new pty
  ASSERT_EQ(c2.open(9600), Status::Ok) << c2.port->last_error();
  c2.send(frame(lms::encode_type_request));
  ASSERT_TRUE(c2.wait_events(2, 1000));
  EXPECT_EQ(c2.ev[1].cmd, 0xBA);
  EXPECT_EQ(std::string(c2.ev[1].data.begin(), c2.ev[1].data.end()), "LMS200;301063;V02.10 ");
}

TEST_F(EmulatorProtocol, CommandLineRunsForItsSeconds) {
  std::string link = link_;
  int rc = -1;
  std::thread t([&] {
    std::vector<std::string> args = {"emulate", "--link", link, "--baud", "19200", "--seconds", "1.5", "--no-pace"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    rc = avc::sim::emulate_main(static_cast<int>(argv.size()), argv.data());
  });
  for (int i = 0; i < 100 && ::access(link.c_str(), F_OK) != 0; ++i) hal::sleep_ns(10 * kNsPerMs);
  {
    RawClient c(link);
    ASSERT_EQ(c.open(19200), Status::Ok) << c.port->last_error();
    c.send(frame(lms::encode_status_request));
    EXPECT_TRUE(c.wait_events(2, 1000));
  }
  t.join();
  EXPECT_EQ(rc, 0);
  EXPECT_NE(::access(link.c_str(), F_OK), 0) << "the symlink is removed at exit";
  std::vector<std::string> bad = {"emulate", "--link", link, "--baud", "12345"};
  std::vector<char*> argv;
  for (auto& a : bad) argv.push_back(a.data());
  EXPECT_NE(avc::sim::emulate_main(static_cast<int>(argv.size()), argv.data()), 0);
}

}  // namespace
