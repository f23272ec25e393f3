// avcd config: good files parse (comments, quotes, CRLF), the printed config re-parses to the
// same values, every bad value is refused with its key, line and reason, the shipped example
// config is valid, and docs/avcd.md documents every key.
#include "config.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

using avcd::AvcdConfig;
using avcd::ConfigError;

std::string printed(const AvcdConfig& c) {
  char* buf = nullptr;
  std::size_t len = 0;
  std::FILE* f = open_memstream(&buf, &len);
  avcd::print_config(c, f);
  std::fclose(f);
  std::string s(buf, len);
  std::free(buf);
  return s;
}

std::vector<ConfigError> parse(const std::string& text, AvcdConfig* cfg = nullptr) {
  AvcdConfig local;
  std::vector<ConfigError> errors;
  avcd::parse_config_text(text, "test.conf", cfg ? cfg : &local, &errors);
  return errors;
}

TEST(Config, DefaultsAreValid) {
  AvcdConfig c;
  std::vector<ConfigError> errors;
  avcd::validate_config(c, &errors);
  for (const auto& e : errors) ADD_FAILURE() << e.to_string();
  EXPECT_TRUE(parse("").empty());
}

TEST(Config, GoodFileSetsValues) {
  const std::string text =
      "# avcd test config\r\n"
      "\r\n"
      "[serial]\r\n"
      "port = termios:/tmp/lms200   # the emulator\r\n"
      "baud = 500000\r\n"
      "[scanner]\n"
      "  height_m = 3.1  \n"
      "range_b_mm = -2.5 ; inline comment\n"
      "[model]\n"
      "path = \"/opt/models/x.avcm\"\n"
      "head = vote\n"
      "[gpio]\n"
      "class_lines = 1, 2, 3, 4, 7\n"
      "heartbeat_line = -1\n"
      "[events]\n"
      "rotate_bytes = 2M\n"
      "[speed]\n"
      "fallback = config\n"
      "fallback_mps = 12.5\n"
      "[front_end]\n"
      "registration = integrate-samples\n";
  AvcdConfig c;
  const auto errors = parse(text, &c);
  for (const auto& e : errors) ADD_FAILURE() << e.to_string();
  EXPECT_EQ(c.serial_port, "termios:/tmp/lms200");
  EXPECT_EQ(c.driver.target_baud, 500000u);
  EXPECT_DOUBLE_EQ(c.front_end.mount.height_m, 3.1);
  EXPECT_DOUBLE_EQ(c.front_end.range.calibration.b_mm, -2.5);
  EXPECT_EQ(c.model.path, "/opt/models/x.avcm");
  EXPECT_EQ(c.model.head, "vote");
  EXPECT_EQ(c.gpio.class_lines, (std::vector<int>{1, 2, 3, 4, 7}));
  EXPECT_EQ(c.gpio.hw.class_code_bits, 5);  // derived by finalize_config
  EXPECT_EQ(c.gpio.hw.class_code_lines[4], 7);
  EXPECT_EQ(c.gpio.hw.heartbeat_line, -1);
  EXPECT_EQ(c.events.rotate_bytes, 2ull << 20);
  EXPECT_FALSE(c.speed.fallback_last_good);
  EXPECT_FLOAT_EQ(c.speed.configured_speed_mps, 12.5f);
  EXPECT_FLOAT_EQ(c.front_end.registration.fallback_speed_mps, 12.5f);  // shared value derived
  EXPECT_EQ(c.front_end.registration.mode, avc::cloud::RegistrationMode::IntegrateSamples);
  // Untouched keys keep their defaults.
  AvcdConfig d;
  EXPECT_EQ(c.driver.angle_deg, d.driver.angle_deg);
  EXPECT_EQ(c.events.path, d.events.path);
}

TEST(Config, VariantReachesTheFrontEnd) {
  AvcdConfig c;
  ASSERT_TRUE(parse("[serial]\nangle_deg = 100\nresolution_cdeg = 25\n", &c).empty());
  EXPECT_EQ(c.front_end.layout.angle_deg, 100);
  EXPECT_EQ(c.front_end.layout.resolution_cdeg, 25);
  EXPECT_EQ(c.front_end.layout.n_beams(), 401u);
}

TEST(Config, PrintedConfigReparsesToTheSameValues) {
  AvcdConfig c;
  ASSERT_TRUE(parse("[scanner]\nheight_m = 2.913\n[camera]\nroi_px = 10, 20, 300, 100\n"
                    "position_m = -1.5, 7.25, 2.82\n[events]\nrotate_bytes = 12345\n[gpio]\nactive_low = yes\n",
                    &c)
                  .empty());
  const std::string once = printed(c);
  AvcdConfig again;
  const auto errors = parse(once, &again);
  for (const auto& e : errors) ADD_FAILURE() << e.to_string();
  EXPECT_EQ(printed(again), once);
  EXPECT_NE(once.find("height_m = 2.913"), std::string::npos);
  EXPECT_NE(once.find("roi_px = 10, 20, 300, 100"), std::string::npos);
  // Every key appears once with its default noted.
  AvcdConfig scratch;
  for (const auto& k : avcd::config_keys(scratch)) {
    EXPECT_NE(once.find("\n" + k.name + " = "), std::string::npos) << k.full_name();
    EXPECT_FALSE(k.doc.empty()) << k.full_name();
  }
}

struct BadCase {
  const char* text;
  const char* key;     ///< expected key ("" for syntax errors)
  int line;            ///< expected line (0: not from a line)
  const char* reason;  ///< substring of the reason
};

class ConfigBad : public ::testing::TestWithParam<BadCase> {};

TEST_P(ConfigBad, RefusedWithKeyLineAndReason) {
  const BadCase& b = GetParam();
  const auto errors = parse(b.text);
  ASSERT_FALSE(errors.empty()) << "accepted: " << b.text;
  bool found = false;
  for (const auto& e : errors) {
    if (e.key == b.key && e.line == b.line && e.reason.find(b.reason) != std::string::npos) found = true;
  }
  std::string all;
  for (const auto& e : errors) all += e.to_string() + "\n";
  EXPECT_TRUE(found) << "wanted key '" << b.key << "' line " << b.line << " reason '" << b.reason << "', got:\n" << all;
  // The printed message names the source, the key and the value.
  const std::string msg = errors.front().to_string();
  EXPECT_EQ(msg.rfind("test.conf", 0), 0u) << msg;
  if (b.key[0] != '\0') {
    EXPECT_NE(all.find(b.key), std::string::npos);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, ConfigBad,
    ::testing::Values(
        BadCase{"[serial]\nbaud = 12345\n", "serial.baud", 2, "not one of 9600, 19200, 38400, 500000"},
        BadCase{"[serial]\nbaud = fast\n", "serial.baud", 2, "not an integer"},
        BadCase{"[serial]\nangle_deg = 180\nresolution_cdeg = 25\n", "serial.resolution_cdeg", 3, "angle_deg = 100"},
        BadCase{"[serial]\nbackoff_initial_ms = 9000\nbackoff_max_ms = 1000\n", "serial.backoff_initial_ms", 2,
                "larger than"},
        BadCase{"[serial]\nunits = inch\n", "serial.units", 2, "not one of mm, cm"},
        BadCase{"[scanner]\nheight_m = -1\n", "scanner.height_m", 2, "out of range [0.5, 20]"},
        BadCase{"[scanner]\nheight_m = 2.75m\n", "scanner.height_m", 2, "not a number"},
        BadCase{"[scanner]\nheight_m = nan\n", "scanner.height_m", 2, "not a number"},
        BadCase{"[scanner]\nheight_m =\n", "scanner.height_m", 2, "not a number"},
        BadCase{"[camera]\nenabled = maybe\n", "camera.enabled", 2, "not a boolean"},
        BadCase{"[camera]\nroi_px = 1, 2, 3\n", "camera.roi_px", 2, "needs 4"},
        BadCase{"[camera]\nroi_px = 600, 0, 100, 100\n", "camera.roi_px", 2, "outside the 640x480 image"},
        BadCase{"[camera]\nroi_px = 0, 0, 100, 0\n", "camera.roi_px", 2, "both"},
        BadCase{"[camera]\nwidth_px = 0\n", "camera.width_px", 2, "both"},
        BadCase{"[gpio]\nclass_lines = 1, 2, 3\n", "gpio.class_lines", 2, "needs 4 to 8"},
        BadCase{"[gpio]\nclass_lines = 1, 2, x, 4\n", "gpio.class_lines", 2, "'x' is not an integer"},
        BadCase{"[gpio]\nstrobe_line = 5\n", "gpio.strobe_line", 2, "line 5 is also"},
        BadCase{"[gpio]\nstrobe_line = -1\n", "gpio.strobe_line", 2, "needs a strobe"},
        BadCase{"[gpio]\nbackend = sysfs\n", "gpio.backend", 2, "not one of gpiod, fake, none"},
        BadCase{"[events]\nrotate_bytes = 100\n", "events.rotate_bytes", 2, "below 4 events"},
        BadCase{"[events]\nrotate_bytes = 1T\n", "events.rotate_bytes", 2, "not a byte count"},
        BadCase{"[events]\nkeep = -1\n", "events.keep", 2, "out of range"},
        BadCase{"[model]\npath =\n", "model.path", 2, "empty"},
        BadCase{"[model]\nhead = best\n", "model.head", 2, "not one of default, svm, vote, vfh"},
        BadCase{"[features]\nnormal_radius_m = 0.3\nfpfh_radius_m = 0.2\n", "features.fpfh_radius_m", 3, "must exceed"},
        BadCase{"[speed]\nfallback_mps = 90\n", "speed.fallback_mps", 2, "outside"},
        BadCase{"[queues]\nscans = 1\n", "queues.scans", 2, "out of range [4, 65536]"},
        // The lane's hard cases (issue 12 §3): range, type, and FrontEndConfig::validate() via its key.
        BadCase{"[weather]\nneighbour_beams = 0\n", "weather.neighbour_beams", 2, "out of range [1, 20]"},
        BadCase{"[weather]\nrepair_outlier_m = far\n", "weather.repair_outlier_m", 2, "not a number"},
        BadCase{"[standing]\nmax_changed_fraction = 1.5\n", "standing.max_changed_fraction", 2, "out of range"},
        BadCase{"[companion]\nenabled = perhaps\n", "companion.enabled", 2, "not a boolean"},
        BadCase{"[companion]\nbin_mm = 5\n", "companion.bin_mm", 2, "did you mean companion.bin_m?"},
        BadCase{"[axles]\nconfirm_max_dy_m = 2\n", "axles.confirm_max_dy_m", 2, "out of range [0.005, 0.5]"},
        BadCase{"[axles]\nenabled = sometimes\n", "axles.enabled", 2, "not a boolean"},
        BadCase{"[axles]\nroad_band_m = 0.3\ncontact_max_height_m = 0.2\n", "axles.contact_max_height_m", 3,
                "contact_max_height_m > road_band_m"},
        BadCase{"[trailer]\nmin_gap_m = 3\nmax_gap_m = 2\n", "trailer.min_gap_m", 2, "min_gap_m < max_gap_m"},
        BadCase{"[trailer]\nsemi_min_trailer_m = x\n", "trailer.semi_min_trailer_m", 2, "not a number"},
        BadCase{"[serial]\nbaut = 9600\n", "serial.baut", 2, "unknown key (did you mean serial.baud?)"},
        BadCase{"[serial]\nbaud = 9600\nbaud = 19200\n", "serial.baud", 3, "set twice (first on line 2)"},
        BadCase{"[serial]\n\n# c\nbaud\n", "", 4, "expected 'key = value'"},
        BadCase{"baud = 9600\n", "baud", 1, "outside any [section]"},
        BadCase{"[serial\nbaud = 9600\n", "", 1, "without ']'"}, BadCase{"[foo]\nx = 1\n", "", 1, "unknown section"}));

TEST(Config, AllErrorsAreReportedNotJustTheFirst) {
  const auto errors = parse("[serial]\nbaud = 1\n[scanner]\nheight_m = x\n[nope]\n[events]\nkeep = -5\n");
  EXPECT_EQ(errors.size(), 4u);
  for (const auto& e : errors) EXPECT_GT(e.line, 0) << e.to_string();
}

TEST(Config, MissingFileNamesThePath) {
  AvcdConfig c;
  std::vector<ConfigError> errors;
  EXPECT_FALSE(avcd::load_config_file("/nonexistent/avcd.conf", &c, &errors));
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].to_string().find("/nonexistent/avcd.conf"), std::string::npos);
}

TEST(Config, ShippedExampleConfigIsValid) {
  AvcdConfig c;
  std::vector<ConfigError> errors;
  const std::string path = std::string(AVC_SOURCE_DIR) + "/tools/avcd/dist/avcd.conf";
  EXPECT_TRUE(avcd::load_config_file(path, &c, &errors));
  for (const auto& e : errors) ADD_FAILURE() << e.to_string();
}

TEST(Config, DocsDescribeEveryKey) {
  std::ifstream in(std::string(AVC_SOURCE_DIR) + "/docs/avcd.md");
  ASSERT_TRUE(in) << "docs/avcd.md missing";
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  AvcdConfig scratch;
  for (const auto& k : avcd::config_keys(scratch)) {
    std::string quoted = "`";  // appends: GCC 12 -O3 -Wrestrict false positive on operator+ chains
    quoted += k.full_name();
    quoted += '`';
    EXPECT_NE(doc.find(quoted), std::string::npos) << k.full_name() << " is not in docs/avcd.md";
  }
}

}  // namespace
