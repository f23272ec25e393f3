// Toll schemes (docs/toll.md): the table parser's errors (line and cause), the first-match rule
// logic, and the shipped tables (tools/avcd/dist/toll/) on the cases the schemes define; the
// avcd loader names file:line.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <string>

#include "avc/pipeline/toll_scheme.hpp"
#include "toll.hpp"

namespace {

using avc::Status;
using avc::pipeline::Event;
using avc::pipeline::TollScheme;

enum Body { kBike = 0, kBus, kTruck, kJeep, kVan, kHatch, kPickup, kSedan, kSuv };

std::string shipped(const char* name) { return std::string(AVC_TOLL_DIR) + "/" + name; }

const char* toll(const TollScheme& s, int body, unsigned axles, bool trailer, float hofa = 1.0f) {
  return s.classes[static_cast<std::size_t>(avc::pipeline::toll_class_of(s, body, axles, trailer, hofa))].name.c_str();
}

const char* tollk(const TollScheme& s, int body, unsigned axles, avc::pipeline::TrailerKind k, float hofa = 1.0f) {
  return s.classes[static_cast<std::size_t>(avc::pipeline::toll_class_of(s, body, axles, k, hofa))].name.c_str();
}
using avc::pipeline::TrailerKind;

std::string parse_error(const std::string& text) {
  TollScheme s;
  std::array<char, 256> why{};
  EXPECT_EQ(avc::pipeline::parse_toll_scheme(text, &s, why), Status::InvalidArgument) << text;
  EXPECT_FALSE(s.loaded());
  return why.data();
}

TEST(TollTable, ErrorsNameTheLineAndTheCause) {
  const std::string head = "scheme,x\nclass,A,1\n";
  EXPECT_EQ(parse_error(head + "rule,B,*,*,*,*\nunclassifiable,A\n"),
            "line 3: rule names a class not declared by an earlier 'class' line");
  EXPECT_EQ(parse_error(head + "rule,A,lorry,*,*,*\n").substr(0, 30), "line 3: bodies must be '*' or ");
  EXPECT_EQ(parse_error(head + "# comment\n\nrule,A,*,2.5,*,*\n").substr(0, 22), "line 5: axles must be ");
  EXPECT_EQ(parse_error(head + "rule,A,*,*,maybe,*\n"), "line 3: trailer must be yes, no, semi, towed or '*'");
  EXPECT_EQ(parse_error(head + "rule,A,*,*,*,high\n").substr(0, 37), "line 3: height over the first axle mu");
  EXPECT_EQ(parse_error(head + "rule,A,*,*,*\n").substr(0, 20), "line 3: expected 'ru");
  EXPECT_EQ(parse_error(head + "class,A,2\n"), "line 3: class declared twice");
  EXPECT_EQ(parse_error(head + "class,B,0\n"), "line 3: class code must be a whole number 1..255");
  EXPECT_EQ(parse_error(head + "toll,A\n").substr(0, 26), "line 3: unknown line kind ");
  EXPECT_EQ(parse_error(head + "rule,A,*,*,*,*\n"), "line 3: no 'unclassifiable,CLASS' line");
  EXPECT_EQ(parse_error("class,A,1\nrule,A,*,*,*,*\nunclassifiable,A\n"), "line 3: no 'scheme,NAME' line");
}

TEST(TollTable, FirstMatchingRuleWinsElseUnclassifiable) {
  TollScheme s;
  std::array<char, 256> why{};
  ASSERT_EQ(avc::pipeline::parse_toll_scheme("scheme,t\nclass,tall,3\nclass,low,4\nclass,nc,9\n"
                                             "rule,tall,van|sedan,2,no,1.9+ # a high roof\n"
                                             "rule,low,van|sedan,2,no,*\nunclassifiable,nc\n",
                                             &s, why),
            Status::Ok)
      << why.data();
  EXPECT_STREQ(toll(s, kVan, 2, false, 2.1f), "tall");
  EXPECT_STREQ(toll(s, kVan, 2, false, 1.2f), "low");
  EXPECT_STREQ(toll(s, kVan, 2, false, std::nanf("")), "low");  // no height: only '*' matches
  EXPECT_STREQ(toll(s, kVan, 3, false), "nc");
  EXPECT_STREQ(toll(s, kVan, 2, true), "nc");
  EXPECT_STREQ(toll(s, -1, 2, false), "nc");  // unknown body
  // yes = either kind; semi and towed one kind each.
  TollScheme k;
  ASSERT_EQ(avc::pipeline::parse_toll_scheme("scheme,k\nclass,semi,1\nclass,towed,2\nclass,any,3\nclass,nc,9\n"
                                             "rule,semi,*,3,semi,*\nrule,towed,*,3,towed,*\nrule,any,*,4,yes,*\n"
                                             "unclassifiable,nc\n",
                                             &k, why),
            Status::Ok)
      << why.data();
  EXPECT_STREQ(tollk(k, kTruck, 3, TrailerKind::Semi), "semi");
  EXPECT_STREQ(tollk(k, kTruck, 3, TrailerKind::Towed), "towed");
  EXPECT_STREQ(tollk(k, kTruck, 3, TrailerKind::None), "nc");
  EXPECT_STREQ(tollk(k, kTruck, 4, TrailerKind::Semi), "any");
  EXPECT_STREQ(tollk(k, kTruck, 4, TrailerKind::Towed), "any");
  Event e;
  e.class_id = kSedan;
  e.axles = 2;
  e.height_over_first_axle_m = 1.0f;
  EXPECT_EQ(avc::pipeline::apply_toll_scheme(s, &e), 4);
  EXPECT_EQ(e.toll_class.view(), "low");
  EXPECT_EQ(e.toll_scheme.view(), "t");
  e.trailer = e.semitrailer = true;
  e.axles = 3;
  (void)avc::pipeline::apply_toll_scheme(k, &e);
  EXPECT_EQ(e.toll_class.view(), "semi");
}

TEST(TollTable, ShippedTls8Plus1) {
  TollScheme s;
  ASSERT_EQ(avcd::load_toll_table(shipped("tls8+1.csv"), &s), "");
  EXPECT_EQ(s.name.view(), "tls8+1");
  EXPECT_STREQ(toll(s, kBike, 2, false), "motorcycle");
  EXPECT_STREQ(toll(s, kSedan, 2, false), "car");
  EXPECT_STREQ(toll(s, kSuv, 3, true), "car_trailer");
  EXPECT_STREQ(toll(s, kVan, 2, false), "van");
  EXPECT_STREQ(toll(s, kVan, 4, true), "car_trailer");
  EXPECT_STREQ(toll(s, kTruck, 3, false), "truck");
  EXPECT_STREQ(toll(s, kTruck, 4, true), "truck_trailer");
  EXPECT_STREQ(toll(s, kTruck, 5, false), "articulated");  // a semitrailer not recognised
  EXPECT_STREQ(tollk(s, kTruck, 4, TrailerKind::Semi), "articulated");
  EXPECT_STREQ(tollk(s, kTruck, 4, TrailerKind::Towed), "truck_trailer");
  EXPECT_STREQ(toll(s, kBus, 2, false), "bus");
  EXPECT_STREQ(toll(s, -1, 2, false), "unclassifiable");
  EXPECT_STREQ(toll(s, kSedan, 0, false), "unclassifiable");  // no axle seen
}

TEST(TollTable, ShippedInvias) {
  TollScheme s;
  ASSERT_EQ(avcd::load_toll_table(shipped("invias.csv"), &s), "");
  EXPECT_EQ(s.name.view(), "invias");
  EXPECT_STREQ(toll(s, kJeep, 2, false), "I");
  EXPECT_STREQ(toll(s, kPickup, 2, false), "I");
  EXPECT_STREQ(toll(s, kBus, 2, false), "II");
  EXPECT_STREQ(toll(s, kTruck, 2, false), "II");
  EXPECT_STREQ(toll(s, kTruck, 3, false), "III");
  EXPECT_STREQ(toll(s, kSedan, 3, true), "III");  // car + one-axle trailer
  EXPECT_STREQ(toll(s, kTruck, 4, false), "III");
  EXPECT_STREQ(toll(s, kTruck, 5, false), "IV");
  EXPECT_STREQ(toll(s, kTruck, 6, true), "V");
  EXPECT_STREQ(toll(s, -1, 7, false), "V");  // the axles decide without a body class
  EXPECT_STREQ(toll(s, kBike, 2, false), "exempt");
  EXPECT_STREQ(toll(s, -1, 2, false), "unclassifiable");
}

TEST(TollTable, LoaderNamesFileAndLine) {
  const std::string path = ::testing::TempDir() + "bad_toll.csv";
  {
    std::ofstream f(path);
    f << "scheme,x\nclass,A,1\nrule,A,*,two,*,*\n";
  }
  TollScheme s;
  const std::string why = avcd::load_toll_table(path, &s);
  EXPECT_EQ(why.substr(0, path.size() + 14), path + ":3: axles must") << why;
  EXPECT_NE(avcd::load_toll_table(path + ".missing", &s).find(": cannot open: "), std::string::npos);
  std::remove(path.c_str());
}

}  // namespace
