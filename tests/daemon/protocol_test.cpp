// SPDX-License-Identifier: MIT
// Command parsing and record formatting of socket protocol v1, byte by byte.
#include <array>
#include <cmath>
#include <cstring>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "quatd/client/binary_frame.hpp"
#include "quatd/client/extras.hpp"
#include "quatd/daemon/protocol.hpp"

namespace quatd::daemon {
namespace {

using nlohmann::json;

TEST(CommandParsing, WatchWithEveryFieldIsParsed) {
  const auto c = parse_command(
      R"({"cmd":"watch","format":"euler","encoding":"binary","rate":50,"frame":"NED"})");
  ASSERT_TRUE(c) << c.error();
  const auto& w = std::get<WatchCommand>(*c);
  EXPECT_TRUE(w.enable);
  EXPECT_EQ(w.format, Format::kEuler);
  EXPECT_EQ(w.encoding, Encoding::kBinary);
  EXPECT_EQ(w.rate_hz, 50.0);
  EXPECT_EQ(w.frame, EarthFrame::kNed);
  EXPECT_FALSE(w.body);
  const auto frd = parse_command(R"({"cmd":"watch","body":"frd"})");
  ASSERT_TRUE(frd) << frd.error();
  EXPECT_EQ(std::get<WatchCommand>(*frd).body, BodyFrame::kFrd);
}

TEST(CommandParsing, GetTakesAnInstantOnEitherClock) {
  const auto t = parse_command(R"({"cmd":"get","at":12.5})");
  ASSERT_TRUE(t) << t.error();
  EXPECT_EQ(std::get<GetCommand>(*t).at_ns, 12'500'000'000);
  EXPECT_FALSE(std::get<GetCommand>(*t).utc);
  EXPECT_FALSE(is_control(*t));
  EXPECT_EQ(command_name(*t), "get");
  const auto u = parse_command(R"({"cmd":"get","at":1700000000.25,"clock":"utc"})");
  ASSERT_TRUE(u) << u.error();
  EXPECT_EQ(std::get<GetCommand>(*u).at_ns, 1'700'000'000'250'000'000);
  EXPECT_TRUE(std::get<GetCommand>(*u).utc);
}

TEST(CommandParsing, WatchRateRangeEndsAreAccepted) {
  for (const double hz : {0.0, kMinWatchRateHz, 1e6}) {
    const auto c = parse_command(fmt::format(R"({{"cmd":"watch","rate":{}}})", hz));
    ASSERT_TRUE(c) << hz << ": " << c.error();
    EXPECT_EQ(std::get<WatchCommand>(*c).rate_hz, hz);
  }
}

TEST(CommandParsing, WatchDisableAndBareCommands) {
  const auto w = parse_command(R"({"cmd":"watch","enable":false})");
  ASSERT_TRUE(w);
  EXPECT_FALSE(std::get<WatchCommand>(*w).enable);
  EXPECT_TRUE(std::holds_alternative<PollCommand>(*parse_command(R"({"cmd":"poll"})")));
  EXPECT_TRUE(std::holds_alternative<StatusCommand>(*parse_command(R"( {"cmd":"status"} )")));
  EXPECT_TRUE(std::holds_alternative<ResetCommand>(*parse_command(R"({"cmd":"reset"})")));
  EXPECT_TRUE(std::holds_alternative<TareCommand>(*parse_command(R"({"cmd":"tare"})")));
  const auto h = parse_command(R"({"cmd":"set_heading","deg":-90.5})");
  ASSERT_TRUE(h);
  EXPECT_EQ(std::get<SetHeadingCommand>(*h).deg, -90.5);
  EXPECT_FALSE(std::get<SetHeadingCommand>(*h).frame);
  const auto ned = parse_command(R"({"cmd":"set_heading","deg":10,"frame":"ned"})");
  ASSERT_TRUE(ned);
  EXPECT_EQ(std::get<SetHeadingCommand>(*ned).frame, EarthFrame::kNed);
  const auto a = parse_command(R"({"cmd":"aid","speed":-2.25})");
  ASSERT_TRUE(a);
  EXPECT_EQ(std::get<AidCommand>(*a).speed_m_s, -2.25);
  EXPECT_EQ(command_name(*a), "aid");
}

TEST(CommandParsing, ControlCommandsAreMarkedAsSuch) {
  EXPECT_TRUE(is_control(*parse_command(R"({"cmd":"reset"})")));
  EXPECT_TRUE(is_control(*parse_command(R"({"cmd":"tare"})")));
  EXPECT_TRUE(is_control(*parse_command(R"({"cmd":"set_heading","deg":1})")));
  EXPECT_TRUE(is_control(*parse_command(R"({"cmd":"aid","speed":3.5})")));
  EXPECT_FALSE(is_control(*parse_command(R"({"cmd":"poll"})")));
  EXPECT_FALSE(is_control(*parse_command(R"({"cmd":"watch"})")));
}

TEST(CommandParsing, BadCommandsNameWhatIsWrong) {
  struct Case {
    const char* line;
    const char* expected_in_message;
  };
  const Case cases[] = {
      {"", "not a JSON object"},
      {"hello", "not a JSON object"},
      {"[1,2]", "not a JSON object"},
      {R"({"cmd":"watch")", "not a JSON object"},
      {R"({"format":"raw"})", "missing 'cmd'"},
      {R"({"cmd":7})", "'cmd' must be a string"},
      {R"({"cmd":"fly"})", "unknown cmd 'fly'"},
      {R"({"cmd":"watch","fromat":"raw"})", "unknown key 'fromat'"},
      {R"({"cmd":"watch","transport":"udp"})", "unknown transport 'udp'"},
      {R"({"cmd":"watch","transport":"shm","encoding":"json"})", "binary frames only"},
      {R"({"cmd":"watch","format":"quat"})", "unknown format 'quat'"},
      {R"({"cmd":"watch","format":3})", "'format' must be a string"},
      {R"({"cmd":"watch","encoding":"xml"})", "unknown encoding 'xml'"},
      {R"({"cmd":"watch","rate":"fast"})", "'rate' must be a number"},
      {R"({"cmd":"watch","rate":-1})", "'rate' -1 out of range"},
      {R"({"cmd":"watch","rate":1e-10})", "'rate' 1e-10 out of range"},
      {R"({"cmd":"watch","rate":1e-300})", "out of range: 0 (every sample) or [0.001, 1e6]"},
      {R"({"cmd":"watch","rate":5e-324})", "'rate' 5e-324 out of range"},
      {R"({"cmd":"watch","rate":0.000999})", "out of range"},
      {R"({"cmd":"watch","frame":"XYZ"})", "unknown frame 'XYZ'"},
      {R"({"cmd":"watch","body":"FRU"})", "unknown body 'FRU' (expected FLU or FRD)"},
      {R"({"cmd":"watch","body":1})", "'body'"},
      {R"({"cmd":"watch","triggers":1})", "'triggers' must be true or false"},
      {R"({"cmd":"watch","enable":"no"})", "'enable' must be true or false"},
      {R"({"cmd":"poll","x":1})", "poll: unknown key 'x'"},
      {R"({"cmd":"set_heading"})", "'deg' must be a number"},
      {R"({"cmd":"set_heading","deg":1e9})", "out of range"},
      {R"({"cmd":"set_heading","deg":1,"frame":"XYZ"})", "unknown frame 'XYZ'"},
      {R"({"cmd":"get"})", "get: 'at' must be a number"},
      {R"({"cmd":"get","at":"now"})", "get: 'at' must be a number"},
      {R"({"cmd":"get","at":1e10})", "out of range [-9e9, 9e9] s"},
      {R"({"cmd":"get","at":1,"clock":"gps"})", "unknown clock 'gps' (expected t or utc)"},
      {R"({"cmd":"get","at":1,"rate":2})", "get: unknown key 'rate'"},
      {R"({"cmd":"aid"})", "'speed' must be a number"},
      {R"({"cmd":"aid","speed":"fast"})", "'speed' must be a number"},
      {R"({"cmd":"aid","speed":400})", "out of range"},
      {R"({"cmd":"aid","speed":1,"deg":2})", "deg"},
  };
  for (const auto& c : cases) {
    const auto r = parse_command(c.line);
    ASSERT_FALSE(r) << c.line;
    EXPECT_NE(r.error().find(c.expected_in_message), std::string::npos)
        << c.line << " -> " << r.error();
  }
}

TEST(CommandParsing, ArbitraryBytesNeverThrow) {
  std::string s;
  for (int i = 0; i < 2000; ++i) {
    s.push_back(static_cast<char>((i * 7919) % 256));
    EXPECT_NO_THROW((void)parse_command(s));
  }
  EXPECT_NO_THROW((void)error_line(s));  // invalid UTF-8 quoted back
}

Snapshot sample_snapshot() {
  Snapshot s;
  s.seq = 42;
  s.raw.t_ns = 1'500'000'000;
  s.raw.gyro = {0.1, -0.2, 0.3};
  s.raw.accel = {0.0, 0.0, 9.81};
  s.raw.mag = fusion::Vec3{20.0, 0.0, -40.0};
  // 90° about z: sensor x points north.
  s.q = fusion::from_axis_angle({0, 0, 1}, std::numbers::pi / 2);
  s.flags = client::kFlagRest | client::kFlagNoMag;
  return s;
}

TEST(RecordFormatting, JsonQuaternionRecordHasTheContractFields) {
  const auto line =
      encode_record(sample_snapshot(), Format::kQuaternion, Encoding::kJson, EarthFrame::kEnu);
  ASSERT_EQ(line.back(), '\n');
  const auto j = json::parse(line);
  EXPECT_EQ(j["class"], "ORIENTATION");
  EXPECT_EQ(j["seq"], 42);
  EXPECT_DOUBLE_EQ(j["t"].get<double>(), 1.5);
  const auto q = sample_snapshot().q;
  EXPECT_EQ(j["q"], json::array({q.w, q.x, q.y, q.z}));  // exact: shortest round trip
  EXPECT_EQ(j["flags"], json::array({"rest", "no_mag"}));
}

TEST(RecordFormatting, JsonMatrixAndEulerFollowTheConventions) {
  const auto m = json::parse(
      encode_record(sample_snapshot(), Format::kMatrix, Encoding::kJson, EarthFrame::kEnu));
  // R of +90° about z: row-major [[0,-1,0],[1,0,0],[0,0,1]].
  const double expected[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  ASSERT_EQ(m["R"].size(), 9u);
  for (int i = 0; i < 9; ++i)
    EXPECT_NEAR(m["R"][i].get<double>(), expected[i], 1e-15) << i;
  const auto e = json::parse(
      encode_record(sample_snapshot(), Format::kEuler, Encoding::kJson, EarthFrame::kEnu));
  EXPECT_NEAR(e["euler"][0].get<double>(), std::numbers::pi / 2, 1e-12);  // yaw
  EXPECT_NEAR(e["euler"][1].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(e["euler"][2].get<double>(), 0.0, 1e-12);
  EXPECT_FALSE(e.contains("q"));
}

TEST(RecordFormatting, JsonRawRecordIsASample) {
  const auto j = json::parse(
      encode_record(sample_snapshot(), Format::kRaw, Encoding::kJson, EarthFrame::kNed));
  EXPECT_EQ(j["class"], "SAMPLE");
  EXPECT_EQ(j["g"], json::array({0.1, -0.2, 0.3}));
  EXPECT_EQ(j["a"], json::array({0.0, 0.0, 9.81}));
  EXPECT_EQ(j["m"], json::array({20.0, 0.0, -40.0}));
  Snapshot no_mag = sample_snapshot();
  no_mag.raw.mag.reset();
  EXPECT_FALSE(json::parse(encode_record(no_mag, Format::kRaw, Encoding::kJson, EarthFrame::kEnu))
                   .contains("m"));
}

TEST(RecordFormatting, StaleFlagIsAddedOnRequest) {
  const auto j = json::parse(encode_record(sample_snapshot(), Format::kQuaternion, Encoding::kJson,
                                           EarthFrame::kEnu, client::kFlagStale));
  EXPECT_EQ(j["flags"], json::array({"rest", "no_mag", "stale"}));
}

std::uint64_t le64(const std::string& b, std::size_t off) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i)
    v = (v << 8) | static_cast<std::uint8_t>(b[off + static_cast<std::size_t>(i)]);
  return v;
}

TEST(RecordFormatting, PollAnswerIsTheJsonRecordPlusAPollMarker) {
  for (const Format f : {Format::kQuaternion, Format::kMatrix, Format::kEuler, Format::kRaw}) {
    const std::string line = poll_answer(sample_snapshot(), f, EarthFrame::kNed, 0);
    ASSERT_EQ(line.back(), '\n');
    json answer = json::parse(line);
    EXPECT_EQ(answer["poll"], true);
    answer.erase("poll");
    EXPECT_EQ(answer,
              json::parse(encode_record(sample_snapshot(), f, Encoding::kJson, EarthFrame::kNed)));
  }
}

TEST(RecordFormatting, BinaryQuaternionFrameLayoutByteByByte) {
  const Snapshot s = sample_snapshot();
  const auto b = encode_record(s, Format::kQuaternion, Encoding::kBinary, EarthFrame::kEnu);
  ASSERT_EQ(b.size(), 24u + 4 * 8);
  EXPECT_EQ(b.substr(0, 4), "QATD");
  EXPECT_EQ(b[4], 1);  // version
  EXPECT_EQ(b[5], 1);  // quaternion
  EXPECT_EQ(static_cast<std::uint8_t>(b[6]), client::kFlagRest | client::kFlagNoMag);
  EXPECT_EQ(b[7], 0);
  EXPECT_EQ(le64(b, 8), 42u);
  EXPECT_EQ(le64(b, 16), 1'500'000'000u);
  const double q[4] = {s.q.w, s.q.x, s.q.y, s.q.z};
  for (std::size_t i = 0; i < 4; ++i) {
    double v;
    const std::uint64_t bits = le64(b, 24 + 8 * i);
    std::memcpy(&v, &bits, 8);
    EXPECT_EQ(v, q[i]) << i;
  }
  // 1.0 in IEEE-754 binary64 is 0x3FF0000000000000: check one value against the standard.
  Snapshot one = s;
  one.q = fusion::Quaternion::identity();
  const auto b1 = encode_record(one, Format::kQuaternion, Encoding::kBinary, EarthFrame::kEnu);
  EXPECT_EQ(le64(b1, 24), 0x3FF0000000000000u);
}

TEST(RecordFormatting, BinaryFramesHaveFixedSizesAndDecode) {
  const Snapshot s = sample_snapshot();
  EXPECT_EQ(encode_record(s, Format::kMatrix, Encoding::kBinary, EarthFrame::kEnu).size(), 96u);
  EXPECT_EQ(encode_record(s, Format::kEuler, Encoding::kBinary, EarthFrame::kEnu).size(), 48u);
  const auto raw = encode_record(s, Format::kRaw, Encoding::kBinary, EarthFrame::kEnu);
  ASSERT_EQ(raw.size(), 96u);
  const auto f =
      client::decode_frame({reinterpret_cast<const std::uint8_t*>(raw.data()), raw.size()});
  ASSERT_TRUE(f);
  EXPECT_EQ(f->format, client::FrameFormat::kRaw);
  EXPECT_EQ(f->values[0], 0.1);
  EXPECT_EQ(f->values[5], 9.81);
  EXPECT_EQ(f->values[8], -40.0);
  Snapshot no_mag = s;
  no_mag.raw.mag.reset();
  const auto r2 = encode_record(no_mag, Format::kRaw, Encoding::kBinary, EarthFrame::kEnu);
  const auto f2 =
      client::decode_frame({reinterpret_cast<const std::uint8_t*>(r2.data()), r2.size()});
  EXPECT_TRUE(std::isnan(f2->values[6]));
  // A wrong magic or a truncated frame does not decode.
  std::string bad = raw;
  bad[0] = 'X';
  EXPECT_FALSE(
      client::decode_frame({reinterpret_cast<const std::uint8_t*>(bad.data()), bad.size()}));
  EXPECT_FALSE(
      client::decode_frame({reinterpret_cast<const std::uint8_t*>(raw.data()), raw.size() - 1}));
}

TEST(RecordFormatting, GreetingAndWatchReply) {
  const auto v = json::parse(version_line("1.2.3"));
  EXPECT_EQ(v, (json{{"class", "VERSION"}, {"release", "1.2.3"}, {"proto", 1}}));
  StreamSettings s;
  s.format = Format::kMatrix;
  s.rate_hz = 10;
  s.frame = EarthFrame::kNwu;
  const auto w = json::parse(watch_line(true, s));
  EXPECT_EQ(w["class"], "WATCH");
  EXPECT_EQ(w["format"], "matrix");
  EXPECT_EQ(w["encoding"], "json");
  EXPECT_EQ(w["rate"], 10.0);
  EXPECT_EQ(w["frame"], "NWU");
  EXPECT_EQ(w["body"], "FLU");
  EXPECT_FALSE(w.contains("triggers"));  // only when asked for
  s.triggers = true;
  EXPECT_EQ(json::parse(watch_line(true, s))["triggers"], true);
  s.body = BodyFrame::kFrd;
  EXPECT_EQ(json::parse(watch_line(true, s))["body"], "FRD");
  EXPECT_EQ(json::parse(error_line("x"))["class"], "ERROR");
}

TEST(RecordFormatting, ATriggerRecordCarriesTheEdgeAndTheOrientationAtIt) {
  Snapshot s = sample_snapshot();
  s.raw.t_ns = 2'250'000'000;
  EncodeOptions o;
  o.format = Format::kEuler;
  o.frame = EarthFrame::kNed;
  const json t = json::parse(trigger_record("camera", 7, s.raw.t_ns, s, o));
  EXPECT_EQ(t["class"], "TRIGGER");
  EXPECT_EQ(t["name"], "camera");
  EXPECT_EQ(t["seq"], 7);  // the edge's count, not the sample's seq
  EXPECT_EQ(t["t"], 2.25);
  const json r = json::parse(encode_record(s, o));
  EXPECT_EQ(t["euler"], r["euler"]);
  EXPECT_EQ(t["flags"], r["flags"]);
  // A raw watch still gets an orientation; no orientation: the reason instead.
  o.format = Format::kRaw;
  EXPECT_TRUE(json::parse(trigger_record("camera", 8, s.raw.t_ns, s, o)).contains("q"));
  const json e = json::parse(
      trigger_record("camera", 9, 5, tl::unexpected<std::string>("get: no sample yet"), o));
  EXPECT_EQ(e["error"], "get: no sample yet");
  EXPECT_FALSE(e.contains("q"));
  EXPECT_EQ(e["t"], 5e-9);
  EXPECT_TRUE(parse_command(R"({"cmd":"watch","triggers":true})"));
  EXPECT_TRUE(
      std::get<WatchCommand>(*parse_command(R"({"cmd":"watch","triggers":true})")).triggers);
}

TEST(RecordFormatting, AnFrdBodyTurnsTheOrientationAndTheBodyVectors) {
  Snapshot s = sample_snapshot();
  s.rate = {0.1, 0.2, 0.3};
  s.lin_acc_body = {1.0, -2.0, 3.0};
  s.lin_acc_enu = {4.0, 5.0, 6.0};
  const std::uint32_t extras = client::extra_bit(client::Extra::kRate) |
                               client::extra_bit(client::Extra::kLinAcc) |
                               client::extra_bit(client::Extra::kLinAccEarth);
  EncodeOptions o;
  o.frame = EarthFrame::kNed;
  o.extras = extras;
  const auto flu = json::parse(encode_record(s, o));
  o.body = BodyFrame::kFrd;
  const auto frd = json::parse(encode_record(s, o));
  // FRD = (x, −y, −z) of FLU for body vectors; earth-frame vectors do not change.
  const auto expect_vector = [](const json& got, std::array<double, 3> want) {
    ASSERT_EQ(got.size(), 3u) << got;
    for (std::size_t i = 0; i < 3; ++i)
      EXPECT_NEAR(got[i].get<double>(), want[i], 1e-12) << got;
  };
  expect_vector(frd["rate"], {0.1, -0.2, -0.3});
  expect_vector(flu["rate"], {0.1, 0.2, 0.3});
  expect_vector(frd["lin_acc"], {1.0, 2.0, -3.0});
  EXPECT_EQ(frd["lin_acc_earth"], flu["lin_acc_earth"]);
  // q_FRD = q_FLU ⊗ (0, 1, 0, 0): the half turn about x on the body side.
  const auto& a = flu["q"];
  const fusion::Quaternion q_flu{a[0], a[1], a[2], a[3]};
  const fusion::Quaternion expect = q_flu * fusion::Quaternion{0, 1, 0, 0};
  const auto& b = frd["q"];
  EXPECT_NEAR(b[0].get<double>(), expect.w, 1e-12);
  EXPECT_NEAR(b[1].get<double>(), expect.x, 1e-12);
  EXPECT_NEAR(b[2].get<double>(), expect.y, 1e-12);
  EXPECT_NEAR(b[3].get<double>(), expect.z, 1e-12);
  // The raw sample is as the source delivered it, in the sensor's own axes.
  o.format = Format::kRaw;
  o.extras = 0;
  const auto raw_frd = json::parse(encode_record(s, o));
  o.body = BodyFrame::kFlu;
  EXPECT_EQ(raw_frd, json::parse(encode_record(s, o)));
}

TEST(CommandParsing, AShmWatchIsBinaryAndASocketWatchIsTheDefault) {
  const auto shm = parse_command(R"({"cmd":"watch","transport":"shm"})");
  ASSERT_TRUE(shm) << shm.error();
  const auto& w = std::get<WatchCommand>(*shm);
  EXPECT_EQ(w.transport, StreamTransport::kShm);
  EXPECT_EQ(w.encoding, Encoding::kBinary);
  const auto explicit_binary =
      parse_command(R"({"cmd":"watch","transport":"shm","encoding":"binary"})");
  ASSERT_TRUE(explicit_binary);
  EXPECT_EQ(std::get<WatchCommand>(*explicit_binary).transport, StreamTransport::kShm);
  const auto socket = parse_command(R"({"cmd":"watch","transport":"socket"})");
  ASSERT_TRUE(socket);
  EXPECT_EQ(std::get<WatchCommand>(*socket).transport, StreamTransport::kSocket);
  EXPECT_FALSE(std::get<WatchCommand>(*socket).encoding);
  EXPECT_EQ(std::get<WatchCommand>(*parse_command(R"({"cmd":"watch"})")).transport,
            StreamTransport::kSocket);
}

TEST(RecordFormatting, AShmWatchAnswerDescribesItsRing) {
  StreamSettings s;
  s.encoding = Encoding::kBinary;
  s.transport = StreamTransport::kShm;
  const auto w = json::parse(watch_line(s, "", RingDescription{8192, 64, 56, 128, 1, 17}));
  EXPECT_EQ(w["class"], "WATCH");
  EXPECT_EQ(w["encoding"], "binary");
  EXPECT_EQ(w["transport"], "shm");
  EXPECT_EQ(w["ring"], (json{{"version", 1},
                             {"header_size", 128},
                             {"slots", 8192},
                             {"slot_size", 64},
                             {"frame_size", 56},
                             {"start", 17}}));
  // A socket watch's answer is as it always was.
  EXPECT_FALSE(json::parse(watch_line(true, StreamSettings{})).contains("transport"));
}

TEST(CommandParsing, WatchNamesItsSource) {
  const auto c = parse_command(R"({"cmd":"watch","source":"imu1"})");
  ASSERT_TRUE(c.has_value()) << c.error();
  EXPECT_EQ(std::get<WatchCommand>(*c).source, "imu1");
  EXPECT_FALSE(std::get<WatchCommand>(parse_command(R"({"cmd":"watch"})").value()).source);
  const auto bad = parse_command(R"({"cmd":"watch","source":1})");
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error(), "watch: 'source' must be a string");
}

TEST(RecordFormatting, ASourceNameFollowsTheSeqAndIsLeftOutWithoutOne) {
  const Snapshot s = sample_snapshot();
  EncodeOptions o;
  const std::string plain = encode_record(s, o);
  o.source = "imu1";
  const std::string named = encode_record(s, o);
  EXPECT_EQ(named.rfind(
                fmt::format(R"({{"class":"ORIENTATION","seq":{},"source":"imu1","t":)", s.seq), 0),
            0u)
      << named;
  // Without the field the record is byte for byte what it was.
  std::string without = named;
  without.erase(without.find(R"(,"source":"imu1")"),
                std::string_view(R"(,"source":"imu1")").size());
  EXPECT_EQ(without, plain);
  o.format = Format::kRaw;
  EXPECT_EQ(json::parse(encode_record(s, o))["source"], "imu1");
  o.encoding = Encoding::kBinary;
  o.source = {};
  const std::string binary = encode_record(s, o);
  o.source = "imu1";
  EXPECT_EQ(encode_record(s, o), binary) << "binary frames carry no name: the client chose it";
  EXPECT_EQ(json::parse(watch_line(true, StreamSettings{}, "imu1"))["source"], "imu1");
  EXPECT_FALSE(json::parse(watch_line(true, StreamSettings{})).contains("source"));
}

}  // namespace
}  // namespace quatd::daemon
