// SPDX-License-Identifier: MIT
// Configuration: every key read, every bad value rejected with the key named.
#include <unistd.h>

#include <cctype>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "../recording/temp_file.hpp"
#include "quatd/daemon/command_line.hpp"
#include "quatd/daemon/config.hpp"
#include "quatd/fusion/param_table.hpp"

namespace quatd::daemon {
namespace {

TEST(Config, DefaultsWhenEmpty) {
  const Config c = parse_config("", "test");
  EXPECT_EQ(c.socket_path, "/run/quatd/quatd.sock");
  EXPECT_EQ(c.socket_mode, 0660u);
  EXPECT_TRUE(c.listen.empty());
  EXPECT_EQ(c.default_frame, EarthFrame::kEnu);
  EXPECT_EQ(c.default_body, BodyFrame::kFlu);
  EXPECT_FALSE(c.filter.vehicle);
  EXPECT_FALSE(c.filter.mag_calibration);
  EXPECT_FALSE(c.control.enabled);
  EXPECT_EQ(c.bias_policy, BiasPolicy::kTrust);
  EXPECT_FALSE(c.allow_root);
  EXPECT_EQ(c.wait_clients, 0u);
  EXPECT_EQ(c.coalesce_us, 0u) << "coalescing adds latency: off unless asked for";
  EXPECT_EQ(c.filter.tau_acc_s, fusion::Params{}.tau_acc_s);
}

TEST(Config, EveryKeyIsRead) {
  const Config c = parse_config(R"(
[source]
uri = "replay:x.csv?speed=0"
[socket]
path = "/tmp/q.sock"
mode = "0600"
group = "quatd"
listen = "127.0.0.1:2947"
max_clients = 5
max_tcp_clients = 3
reserved_local_clients = 2
max_clients_per_peer = 4
line_timeout_s = 2.5
[output]
queue_bytes = 1000
queue_records = 10
frame = "NED"
body = "frd"
declination_deg = -4.5
stale_after_s = 2
[filter]
tau_acc_s = 1.5
tau_mag_s = 4
use_mag = false
max_gap_s = 0.25
init_duration_s = 2
vehicle = true
online_calibration = true
[trigger]
lines = ["camera=gpiochip0:17", "lidar_sync=/dev/gpiochip1:3"]
[calibration]
mounting = [0.0, 1.0, 0.0, 0.0]
gyro_bias = [0.1, 0.2, 0.3]
accel_offset = [1, 2, 3]
accel_matrix = [2, 0, 0, 0, 2, 0, 0, 0, 2]
mag_hard_iron = [4, 5, 6]
mag_soft_iron = [1, 0, 0, 0, 1, 0, 0, 0, 3]
[control]
enabled = true
allow_uids = [0, 1000]
allow_gids = [27]
[state]
file = "/var/lib/quatd/bias.json"
bias_policy = "relearn"
[daemon]
allow_root = true
wait_clients = 2
drain_timeout_s = 1.5
coalesce_us = 1000
log_level = "debug"
log_target = "stderr"
)",
                                "test");
  ASSERT_EQ(c.sources.size(), 1u);
  EXPECT_EQ(c.sources[0].uri, "replay:x.csv?speed=0");
  EXPECT_EQ(c.sources[0].name, "imu0");
  EXPECT_EQ(c.socket_path, "/tmp/q.sock");
  EXPECT_EQ(c.socket_mode, 0600u);
  EXPECT_EQ(c.socket_group, "quatd");
  EXPECT_EQ(c.listen, "127.0.0.1:2947");
  EXPECT_EQ(c.max_clients, 5u);
  EXPECT_EQ(c.max_tcp_clients, 3u);
  EXPECT_EQ(c.reserved_local_clients, 2u);
  EXPECT_EQ(c.max_clients_per_peer, 4u);
  EXPECT_EQ(c.line_timeout_s, 2.5);
  EXPECT_EQ(c.queue.max_bytes, 1000u);
  EXPECT_EQ(c.queue.max_records, 10u);
  EXPECT_EQ(c.default_frame, EarthFrame::kNed);
  EXPECT_EQ(c.default_body, BodyFrame::kFrd);
  EXPECT_TRUE(c.filter.vehicle);
  EXPECT_TRUE(c.filter.mag_calibration);
  ASSERT_EQ(c.triggers.size(), 2u);
  EXPECT_EQ(c.triggers[0], (TriggerSpec{"camera", "gpiochip0", 17}));
  EXPECT_EQ(c.triggers[1], (TriggerSpec{"lidar_sync", "/dev/gpiochip1", 3}));
  EXPECT_EQ(c.declination_deg, -4.5);
  EXPECT_EQ(c.stale_after_s, 2.0);
  EXPECT_EQ(c.filter.tau_acc_s, 1.5);
  EXPECT_EQ(c.filter.tau_mag_s, 4.0);
  EXPECT_FALSE(c.filter.use_mag);
  EXPECT_EQ(c.filter.max_gap_s, 0.25);
  EXPECT_EQ(c.filter.init_duration_s, 2.0);
  EXPECT_EQ(c.calibration.mounting, (fusion::Quaternion{0, 1, 0, 0}));
  EXPECT_EQ(c.calibration.gyro_bias, (fusion::Vec3{0.1, 0.2, 0.3}));
  EXPECT_EQ(c.calibration.accel_offset, (fusion::Vec3{1, 2, 3}));
  EXPECT_EQ(c.calibration.accel_matrix(1, 1), 2.0);
  EXPECT_EQ(c.calibration.mag_hard_iron, (fusion::Vec3{4, 5, 6}));
  EXPECT_EQ(c.calibration.mag_soft_iron(2, 2), 3.0);
  EXPECT_TRUE(c.control.enabled);
  EXPECT_EQ(c.control.uids, (std::vector<uid_t>{0, 1000}));
  EXPECT_EQ(c.control.gids, (std::vector<gid_t>{27}));
  EXPECT_EQ(c.state_file, "/var/lib/quatd/bias.json");
  EXPECT_EQ(c.bias_policy, BiasPolicy::kRelearn);
  EXPECT_TRUE(c.allow_root);
  EXPECT_EQ(c.wait_clients, 2u);
  EXPECT_EQ(c.drain_timeout_s, 1.5);
  EXPECT_EQ(c.coalesce_us, 1000u);
  EXPECT_EQ(c.log_level, "debug");
  EXPECT_EQ(c.log_target, "stderr");
  EXPECT_NO_THROW(validate(c));
}

TEST(Config, OctalModeAsTomlInteger) {
  EXPECT_EQ(parse_config("[socket]\nmode = 0o640\n", "t").socket_mode, 0640u);
}

std::string error_of(const std::string& toml) {
  try {
    Config c = parse_config(toml, "test.toml");
    if (c.sources.empty()) c.sources.push_back({"imu0", "replay:x", {}, {}, {}, {}, {}});
    validate(c);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, EveryBadValueNamesItsKey) {
  struct Case {
    std::string toml;
    const char* key;
  };
  const Case cases[] = {
      {"[sokcet]\npath = \"x\"", "sokcet"},
      {"source = 3", "source"},
      {"[source]\nuri = 3", "source.uri"},
      {"[source]\nur = \"x\"", "source.ur"},
      {"[socket]\npath = 1", "socket.path"},
      {"[socket]\npath = \"\"", "socket.path"},
      {"[socket]\npath = \"/" + std::string(200, 'a') + "\"", "socket.path"},
      {"[socket]\nmode = \"0999\"", "socket.mode"},
      {"[socket]\nmode = \"rw\"", "socket.mode"},
      {"[socket]\nmode = true", "socket.mode"},
      {"[socket]\nlisten = \"localhost\"", "socket.listen"},
      {"[socket]\nlisten = \"example.com:80\"", "socket.listen"},
      {"[socket]\nlisten = \"127.0.0.1:0\"", "socket.listen"},
      {"[socket]\nlisten = \"127.0.0.1:70000\"", "socket.listen"},
      {"[socket]\nmax_clients = 0", "socket.max_clients"},
      {"[socket]\nmax_clients = 1.5", "socket.max_clients"},
      {"[socket]\nmax_clients = 100001", "socket.max_clients"},
      {"[socket]\nmax_tcp_clients = -1", "socket.max_tcp_clients"},
      {"[socket]\nmax_tcp_clients = 100001", "socket.max_tcp_clients"},
      {"[socket]\nreserved_local_clients = 100001", "socket.reserved_local_clients"},
      {"[socket]\nmax_clients_per_peer = -2", "socket.max_clients_per_peer"},
      {"[socket]\nline_timeout_s = -1", "socket.line_timeout_s"},
      {"[socket]\nline_timeout_s = 3601", "socket.line_timeout_s"},
      {"[output]\nqueue_bytes = -1", "output.queue_bytes"},
      {"[output]\nqueue_bytes = 0\nqueue_records = 0", "output.queue_bytes"},
      {"[output]\nframe = \"NEU\"", "output.frame"},
      {"[output]\nbody = \"FRU\"", "output.body"},
      {"[trigger]\nlines = \"camera=gpiochip0:1\"", "trigger.lines"},
      {"[trigger]\nlines = [1]", "trigger.lines"},
      {"[trigger]\nlines = [\"camera\"]", "trigger.lines"},
      {"[trigger]\nlines = [\"=gpiochip0:1\"]", "trigger.lines"},
      {"[trigger]\nlines = [\"a b=gpiochip0:1\"]", "trigger.lines"},
      {"[trigger]\nlines = [\"cam=:1\"]", "trigger.lines"},
      {"[trigger]\nlines = [\"cam=gpiochip0:x\"]", "trigger.lines"},
      {"[trigger]\nlines = [\"cam=gpiochip0:99999\"]", "trigger.lines"},
      {"[trigger]\nlines = [\"a=c:1\", \"a=c:2\"]", "trigger.lines"},
      {"[trigger]\nlines = [\"a=c:1\", \"b=c:1\"]", "trigger.lines"},
      {"[trigger]\nline = []", "trigger.line"},
      {"[filter]\nvehicle = 1", "filter.vehicle"},
      {"[filter]\nonline_calibration = \"yes\"", "filter.online_calibration"},
      {"[output]\ndeclination_deg = 181", "output.declination_deg"},
      {"[output]\nstale_after_s = 0", "output.stale_after_s"},
      {"[filter]\ntau_acc_s = -1", "filter.tau_acc_s"},
      {"[filter]\ntau_acc_s = \"3\"", "filter.tau_acc_s"},
      {"[filter]\ntau_mag_s = 0", "filter.tau_mag_s"},
      {"[filter]\nuse_mag = 1", "filter.use_mag"},
      {"[filter]\nmax_gap_s = nan", "filter.max_gap_s"},
      {"[filter]\ninit_duration_s = inf", "filter.init_duration_s"},
      {"[filter]\ntau = 1", "filter.tau"},
      {"[calibration]\nmounting = [1, 0, 0]", "calibration.mounting"},
      {"[calibration]\nmounting = [2, 0, 0, 0]", "calibration.mounting"},
      {"[calibration]\ngyro_bias = [0, 0, \"x\"]", "calibration.gyro_bias"},
      {"[calibration]\naccel_offset = 1", "calibration.accel_offset"},
      {"[calibration]\naccel_matrix = [0,0,0, 0,0,0, 0,0,0]", "calibration.accel_matrix"},
      {"[calibration]\nmag_hard_iron = [1, 2]", "calibration.mag_hard_iron"},
      {"[calibration]\nmag_soft_iron = [1, 2, 3]", "calibration.mag_soft_iron"},
      {"[calibration]\nmag_soft_iron = [1,0.1,0, 0.2,1,0, 0,0,1]", "calibration.mag_soft_iron"},
      {"[calibration]\nmag_soft_iron = [-1,0,0, 0,1,0, 0,0,-1]", "calibration.mag_soft_iron"},
      {"[calibration]\nmag_hard_iron = [1, nan, 3]", "calibration.mag_hard_iron"},
      {"[calibration]\nfile = \"\"", "calibration.file"},
      {"[calibration]\nfile = 3", "calibration.file"},
      {"[calibration]\nquality = 3", "calibration.quality"},
      {"[control]\nenabled = \"yes\"", "control.enabled"},
      {"[control]\nallow_uids = [-1]", "control.allow_uids"},
      {"[control]\nallow_gids = \"wheel\"", "control.allow_gids"},
      {"[state]\nbias_policy = \"forget\"", "state.bias_policy"},
      {"[state]\nfile = false", "state.file"},
      {"[daemon]\nallow_root = \"no\"", "daemon.allow_root"},
      {"[daemon]\nwait_clients = -2", "daemon.wait_clients"},
      {"[daemon]\ndrain_timeout_s = -1", "daemon.drain_timeout_s"},
      {"[daemon]\ncoalesce_us = 20001", "daemon.coalesce_us"},
      {"[daemon]\nlog_level = \"loud\"", "daemon.log_level"},
      {"[daemon]\nlog_target = \"syslog\"", "daemon.log_target"},
  };
  for (const auto& c : cases) {
    const std::string msg = error_of(c.toml);
    ASSERT_FALSE(msg.empty()) << c.toml;
    EXPECT_EQ(msg.rfind(c.key, 0), 0u) << c.toml << " -> " << msg;
  }
}

TEST(Config, TriggerLineMessagesSayWhatIsWrong) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"[\"camera\"]", "'camera' is malformed (expected NAME=CHIP:LINE"},
      {"[\"a b=gpiochip0:1\"]", "bad name"},
      {"[\"cam=:1\"]", "names no chip"},
      {"[\"cam=gpiochip0:99999\"]", "bad line offset"},
      {"[\"a=c:1\", \"a=c:2\"]", "the name 'a' is given twice"},
      {"[\"a=c:1\", \"b=c:1\"]", "c:1 is given twice"},
  };
  for (const auto& [lines, what] : cases) {
    const std::string msg = error_of("[trigger]\nlines = " + lines);
    EXPECT_NE(msg.find(what), std::string::npos) << lines << " -> " << msg;
  }
}

TEST(Config, SoftIronMessagesSayWhatIsWrong) {
  EXPECT_NE(
      error_of("[calibration]\nmag_soft_iron = [1,0.1,0, 0.2,1,0, 0,0,1]").find("not symmetric"),
      std::string::npos);
  EXPECT_NE(error_of("[calibration]\nmag_soft_iron = [-1,0,0, 0,1,0, 0,0,-1]")
                .find("not positive definite"),
            std::string::npos);
}

class CalibrationFile : public ::testing::Test {
 protected:
  std::string write(const std::string& text) {
    std::ofstream(path_) << text;
    return path_;
  }
  std::string error_of_file(const std::string& text, const std::string& config = "") {
    try {
      Config c = parse_config(config, "quatd.toml");
      c.calibration_file = write(text);
      resolve_calibration_file(c);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  }
  void TearDown() override { std::remove(path_.c_str()); }
  std::string path_ = ::testing::TempDir() + "quatd_cal_" +
                      ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".toml";
};

TEST_F(CalibrationFile, ItsKeysAndQualityAreRead) {
  Config c = parse_config("[calibration]\nmounting = [0.0, 1.0, 0.0, 0.0]\n", "t");
  c.calibration_file = write(R"([calibration]
gyro_bias = [0.01, 0.02, 0.03]
mag_hard_iron = [20, -10, 5]
mag_soft_iron = [1.1, 0.05, 0, 0.05, 0.9, 0, 0, 0, 1.01]
[calibration.quality]
source = "cal.csv"
mag_coverage_pct = 93.0
)");
  resolve_calibration_file(c);
  EXPECT_EQ(c.calibration.gyro_bias, (fusion::Vec3{0.01, 0.02, 0.03}));
  EXPECT_EQ(c.calibration.mag_hard_iron, (fusion::Vec3{20, -10, 5}));
  EXPECT_EQ(c.calibration.mag_soft_iron(0, 1), 0.05);
  EXPECT_EQ(c.calibration.mounting, (fusion::Quaternion{0, 1, 0, 0}));  // kept from the config
  EXPECT_NE(c.calibration_quality.find("\"mag_coverage_pct\""), std::string::npos);
  EXPECT_NE(c.calibration_quality.find("cal.csv"), std::string::npos);
}

TEST_F(CalibrationFile, BadFilesNameTheFileAndTheProblem) {
  const auto has = [](const std::string& msg, const std::string& what) {
    return msg.find(what) != std::string::npos;
  };
  std::string m = error_of_file("[calibration]\nmag_soft_iron = [1,0.3,0, 0.1,1,0, 0,0,1]\n");
  EXPECT_TRUE(has(m, path_) && has(m, "calibration.mag_soft_iron") && has(m, "not symmetric")) << m;
  m = error_of_file("[calibration]\naccel_matrix = [1,2,3, 2,4,6, 0,0,1]\n");
  EXPECT_TRUE(has(m, "calibration.accel_matrix") && has(m, "singular")) << m;
  m = error_of_file("[calibration]\ngyro_bias = [0, inf, 0]\n");
  EXPECT_TRUE(has(m, "calibration.gyro_bias") && has(m, "finite")) << m;
  m = error_of_file("[filter]\ntau_acc_s = 1\n");
  EXPECT_TRUE(has(m, "filter") && has(m, "unknown table")) << m;
  m = error_of_file("[calibration]\ngyro_bias = [0, 0, 0]\n",
                    "[calibration]\ngyro_bias = [1, 0, 0]\n");
  EXPECT_TRUE(has(m, "both")) << m;
  m = error_of_file("[calibration\n");
  EXPECT_TRUE(has(m, path_ + ":1")) << m;
  Config c;
  c.calibration_file = "/nonexistent/cal.toml";
  EXPECT_THROW(resolve_calibration_file(c), ConfigError);
}

TEST(Config, TomlSyntaxErrorNamesFileAndLine) {
  const std::string msg = error_of("[socket]\npath = \n");
  EXPECT_NE(msg.find("test.toml:2"), std::string::npos) << msg;
}

TEST(Config, ARedundantOutputReadsItsBoundsAndRefusesWhatCannotWork) {
  const std::string two =
      "[[source]]\nname = \"a\"\nuri = \"sim:\"\n"
      "[[source]]\nname = \"b\"\nuri = \"sim:\"\n";
  const Config c = parse_config(two +
                                    "[redundant]\nname = \"body\"\nsources = [\"b\", \"a\"]\n"
                                    "tilt_bound_deg = 5\nreadmit_s = 1.5\n",
                                "t");
  validate(c);
  ASSERT_TRUE(c.redundant);
  EXPECT_EQ(c.redundant->name, "body");
  EXPECT_EQ(c.redundant->members, (std::vector<std::string>{"b", "a"}));
  EXPECT_DOUBLE_EQ(c.redundant->tilt_bound_deg, 5.0);
  EXPECT_DOUBLE_EQ(c.redundant->readmit_s, 1.5);
  EXPECT_DOUBLE_EQ(c.redundant->rate_bound_deg_s, RedundancySettings{}.rate_bound_deg_s);
  const auto error = [&](const std::string& table) {
    try {
      validate(parse_config(two + table, "t"));
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(error("[redundant]\nsources = [\"a\", \"b\"]\n"),
              ::testing::HasSubstr("redundant.name: the redundant output needs a name"));
  EXPECT_THAT(error("[redundant]\nname = \"a\"\nsources = [\"a\", \"b\"]\n"),
              ::testing::HasSubstr("redundant.name: 'a' is already a source's name"));
  EXPECT_THAT(error("[redundant]\nname = \"r\"\nsources = [\"a\", \"a\"]\n"),
              ::testing::HasSubstr("redundant.sources: 'a' is given twice"));
  EXPECT_THAT(error("[redundant]\nname = \"r\"\nsources = [\"a\", 3]\n"),
              ::testing::HasSubstr("redundant.sources: expected an array of strings"));
  EXPECT_THAT(error("[redundant]\nname = \"r\"\nsources = [\"a\", \"b\"]\ntilt_bound_deg = 0\n"),
              ::testing::HasSubstr("redundant.tilt_bound_deg"));
  EXPECT_THAT(error("[redundant]\nname = \"r\"\nsources = [\"a\", \"b\"]\nbound = 1\n"),
              ::testing::HasSubstr("redundant.bound: unknown key"));
  // The command line keeps the file's bounds and names the bad value.
  CommandLine cli;
  cli.redundant = "out=a,b";
  Config from_file = c;
  cli.apply(from_file);
  EXPECT_EQ(from_file.redundant->name, "out");
  EXPECT_DOUBLE_EQ(from_file.redundant->tilt_bound_deg, 5.0);
  cli.redundant = "out";
  EXPECT_THROW(cli.apply(from_file), ConfigError);
}

// docs/configuration.md has a row for every filter parameter, with its real default; and each
// [filter] key sets its parameter.
TEST(Config, EveryFilterParameterIsAKeyAndDocumentedWithItsDefault) {
  std::ifstream in(std::string(QUATD_SOURCE_DIR) + "/docs/configuration.md");
  ASSERT_TRUE(in) << "docs/configuration.md";
  std::stringstream doc;
  doc << in.rdbuf();
  const std::string text = doc.str();
  const fusion::Params defaults;
  for (const auto& p : fusion::param_specs()) {
    const std::string row = fmt::format("| `filter.{}` |", p.key);
    const auto at = text.find(row);
    ASSERT_NE(at, std::string::npos) << "docs/configuration.md has no row " << row;
    // | key | flag | type | `default` | ...: the fourth cell, after the third bar past the first.
    std::size_t cell = at;
    for (int i = 0; i < 3; ++i)
      cell = text.find('|', cell + 1);
    const auto open = text.find('`', cell);
    const auto close = text.find('`', open + 1);
    const std::string shown = text.substr(open + 1, close - open - 1);
    if (p.flag) {
      EXPECT_EQ(shown, defaults.*p.flag ? "true" : "false") << p.key;
    } else {
      EXPECT_EQ(std::stod(shown), defaults.*p.number) << p.key << " is documented as " << shown;
    }
    // The key sets it: to its range's end (or the flag flipped).
    const std::string value = p.flag
                                  ? (defaults.*p.flag ? "false" : "true")
                                  : fmt::format("{}", defaults.*p.number == p.max ? p.min : p.max);
    const Config c = parse_config(fmt::format("[filter]\n{} = {}\n", p.key, value), "t");
    if (p.flag) {
      EXPECT_NE(c.filter.*p.flag, defaults.*p.flag) << p.key;
    } else {
      EXPECT_NE(c.filter.*p.number, defaults.*p.number) << p.key;
    }
  }
}

TEST(Config, MissingSourceIsAnError) {
  try {
    validate(parse_config("", "t"));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("source.uri", 0), 0u);
  }
}

int parse_cli(CommandLine& cli, std::vector<std::string> args) {
  CLI::App app;
  cli.add_to(app);
  args.insert(args.begin(), "quatd");
  std::vector<char*> argv;
  for (auto& a : args)
    argv.push_back(a.data());
  app.parse(static_cast<int>(argv.size()), argv.data());
  return 0;
}

TEST(CommandLine, FlagsOverrideTheFile) {
  testing::TempDir dir;
  const auto file = dir.write("q.toml", R"(
[source]
uri = "replay:a.csv"
[socket]
path = "/tmp/a.sock"
[output]
frame = "NED"
[filter]
tau_acc_s = 7
)");
  CommandLine cli;
  parse_cli(cli, {"--config",
                  file,
                  "--source",
                  "replay:b.csv",
                  "--socket",
                  "/tmp/b.sock",
                  "--listen",
                  "127.0.0.1:5000",
                  "--frame",
                  "nwu",
                  "--wait-clients",
                  "3",
                  "--allow-root",
                  "--queue-records",
                  "99",
                  "--body",
                  "FRD",
                  "--vehicle",
                  "--trigger",
                  "cam=gpiochip0:5",
                  "--trigger",
                  "imu2=gpiochip0:6"});
  const Config c = cli.build();
  ASSERT_EQ(c.sources.size(), 1u);
  EXPECT_EQ(c.sources[0].uri, "replay:b.csv");
  EXPECT_EQ(c.socket_path, "/tmp/b.sock");
  EXPECT_EQ(c.listen, "127.0.0.1:5000");
  EXPECT_EQ(c.default_frame, EarthFrame::kNwu);
  EXPECT_EQ(c.default_body, BodyFrame::kFrd);
  EXPECT_TRUE(c.filter.vehicle);
  ASSERT_EQ(c.triggers.size(), 2u);
  EXPECT_EQ(c.triggers[1], (TriggerSpec{"imu2", "gpiochip0", 6}));
  EXPECT_EQ(c.wait_clients, 3u);
  EXPECT_TRUE(c.allow_root);
  EXPECT_EQ(c.queue.max_records, 99u);
  EXPECT_EQ(c.filter.tau_acc_s, 7.0);  // from the file: no flag for it
}

TEST(CommandLine, BadFlagValuesNameTheFlag) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--source", "replay:x", "--socket-mode", "8"}, "--socket-mode"},
      {{"--source", "replay:x", "--frame", "up"}, "--frame"},
      {{"--source", "replay:x", "--body", "up"}, "--body"},
      {{"--source", "replay:x", "--trigger", "cam"}, "--trigger"},
      {{"--source", "replay:x", "--trigger", "a=c:1", "--trigger", "a=c:2"}, "--trigger"},
      {{"--source", "replay:x", "--bias-policy", "maybe"}, "--bias-policy"},
      {{"--source", "replay:x", "--max-clients", "0"}, "--max-clients"},
      {{"--source", "replay:x", "--max-clients", "100001"}, "--max-clients"},
      {{"--source", "replay:x", "--max-tcp-clients", "100001"}, "--max-tcp-clients"},
      {{"--source", "replay:x", "--reserved-local-clients", "100001"}, "--reserved-local-clients"},
      {{"--source", "replay:x", "--max-clients-per-peer", "100001"}, "--max-clients-per-peer"},
      {{"--source", "replay:x", "--line-timeout", "-1"}, "--line-timeout"},
      {{"--source", "replay:x", "--line-timeout", "3601"}, "--line-timeout"},
      {{"--source", "replay:x", "--listen", "2947", "--max-clients", "4"},
       "socket.reserved_local_clients"},
      {{"--source", "replay:x", "--drain-timeout", "-3"}, "--drain-timeout"},
      {{"--source", "replay:x", "--coalesce-us", "50000"}, "--coalesce-us"},
      {{"--source", "replay:x", "--listen", "nowhere"}, "socket.listen"},
      {{"--source", "replay:x", "--log-level", "chatty"}, "daemon.log_level"},
      {{}, "source.uri"},
  };
  for (const auto& [args, key] : cases) {
    CommandLine cli;
    parse_cli(cli, args);
    try {
      (void)cli.build();
      ADD_FAILURE() << key;
    } catch (const ConfigError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(key, 0), 0u) << e.what();
    }
  }
}

TEST(Config, ExampleFileWithEveryKeyUncommentedIsValid) {
  // daemon/quatd.toml shows every key (commented out but for the two it sets): uncomment them
  // all and parse.
  std::istringstream in(testing::read_file(QUATD_SOURCE_DIR "/daemon/quatd.toml"));
  std::string text, line;
  int keys = 0;
  while (std::getline(in, line)) {
    if (line.size() > 1 && line[0] == '#' && std::isalpha(static_cast<unsigned char>(line[1])) &&
        line.find(" = ") != std::string::npos)
      line = line.substr(1);
    if (!line.empty() && std::isalpha(static_cast<unsigned char>(line[0])) &&
        line.find(" = ") != std::string::npos)
      ++keys;
    text += line + "\n";
  }
  EXPECT_GE(keys, 30);
  const Config c = parse_config(text, "quatd.toml");
  EXPECT_NO_THROW(validate(c));
  EXPECT_EQ(c.state_file, "/var/lib/quatd/gyro_bias.json");
}

TEST(CommandLine, CalibrationFlagReadsTheFileAfterTheConfig) {
  testing::TempDir dir;
  const auto cal = dir.write("cal.toml", "[calibration]\nmag_hard_iron = [1, 2, 3]\n");
  const auto conf = dir.write("q.toml", "[calibration]\nfile = \"/nonexistent.toml\"\n");
  CommandLine cli;
  parse_cli(cli, {"--config", conf, "--source", "replay:x", "--calibration", cal});
  const Config c = cli.build();
  EXPECT_EQ(c.calibration_file, cal);
  EXPECT_EQ(c.calibration.mag_hard_iron, (fusion::Vec3{1, 2, 3}));
  CommandLine bad;
  parse_cli(bad, {"--source", "replay:x", "--calibration", dir.file("missing.toml")});
  EXPECT_THROW((void)bad.build(), ConfigError);
}

TEST(Config, ShippedExampleKeepsTheGyroBiasWhichIsOffByDefault) {
  // docs/configuration.md: state.file defaults to "" (off); the installed quatd.toml turns it
  // on, in the service's StateDirectory.
  EXPECT_EQ(Config{}.state_file, "");
  const Config c = load_config_file(QUATD_SOURCE_DIR "/daemon/quatd.toml");
  EXPECT_EQ(c.state_file, "/var/lib/quatd/gyro_bias.json");
}

TEST(CommandLine, MissingConfigFileIsAConfigError) {
  CommandLine cli;
  parse_cli(cli, {"--config", "/nonexistent/quatd.toml", "--source", "replay:x"});
  EXPECT_THROW((void)cli.build(), ConfigError);
}

TEST(Config, SourceTablesGiveEachImuItsNameUriMountingAndFiles) {
  testing::TempDir dir;
  const auto cal = dir.write("imu1.toml", "[calibration]\nmag_hard_iron = [1, 2, 3]\n");
  Config c = parse_config(fmt::format(R"([[source]]
name = "front"
uri = "sim:?chip=mpu6500"
mounting = [0.0, 0.0, 0.0, 1.0]
state_file = "/var/lib/quatd/front.json"

[[source]]
uri = "sim:?chip=bmi160"
calibration_file = "{}"

[calibration]
mounting = [0.7071067811865476, 0.0, 0.0, 0.7071067811865476]
)",
                                      cal),
                          "test");
  resolve_calibration_file(c);
  validate(c);
  ASSERT_EQ(c.sources.size(), 2u);
  EXPECT_EQ(c.sources[0].name, "front");
  EXPECT_EQ(c.sources[1].name, "imu1") << "unnamed: imu + its position";
  EXPECT_EQ(c.sources[0].uri, "sim:?chip=mpu6500");
  EXPECT_EQ(c.sources[0].calibration.mounting, (fusion::Quaternion{0, 0, 0, 1}));
  EXPECT_EQ(c.sources[1].calibration.mounting, c.calibration.mounting)
      << "without its own mounting a source takes calibration.mounting";
  EXPECT_EQ(c.sources[1].calibration.mag_hard_iron, (fusion::Vec3{1, 2, 3}));
  EXPECT_EQ(c.sources[0].calibration.mag_hard_iron, (fusion::Vec3{0, 0, 0}));
  EXPECT_EQ(state_file_of(c, 0), "/var/lib/quatd/front.json");
  EXPECT_EQ(state_file_of(c, 1), "");
  EXPECT_EQ(calibration_file_of(c, 1), cal);
}

TEST(Config, BadSourceNamesAndSharedFilesAreRefusedNamingThem) {
  EXPECT_EQ(error_of("[[source]]\nname = \"a\"\nuri = \"x:\"\n[[source]]\nname = \"a\"\nuri = "
                     "\"y:\"\n"),
            "source.name: the source name 'a' is given twice (each source needs its own)");
  EXPECT_EQ(error_of("[[source]]\nname = \"\"\nuri = \"x:\"\n"),
            "source[0].name: source name '' is empty");
  EXPECT_EQ(error_of("[[source]]\nname = \"left imu\"\nuri = \"x:\"\n"),
            "source[0].name: source name 'left imu' has characters not allowed (letters, digits, "
            "'_' and '-' only)");
  EXPECT_EQ(error_of("[[source]]\nuri = \"x:\"\n[[source]]\nuri = \"y:\"\n[state]\nfile = "
                     "\"/tmp/b.json\"\n"),
            "state.file: one gyro bias file cannot serve 2 sources; give each [[source]] its own "
            "state_file");
  EXPECT_EQ(error_of("[[source]]\nuri = \"x:\"\nstate_file = \"/tmp/b\"\n[[source]]\nuri = "
                     "\"y:\"\nstate_file = \"/tmp/b\"\n"),
            "source.state_file: sources 'imu0' and 'imu1' both keep their gyro bias in '/tmp/b'");
  EXPECT_EQ(error_of("[[source]]\nname = \"b\"\n"), "source.uri: source 'b' has no uri");
  EXPECT_EQ(error_of("[[source]]\nuri = \"x:\"\nmount = 1\n"), "source[0].mount: unknown key");
}

TEST(CommandLine, RepeatedSourceFlagsAreNamedOrNumbered) {
  CommandLine cli;
  parse_cli(cli, {"--source", "replay:a.csv?speed=0", "--source", "right=sim:?chip=bmi160&rate=400",
                  "--source", "sim:"});
  const Config c = cli.build();
  ASSERT_EQ(c.sources.size(), 3u);
  EXPECT_EQ(c.sources[0].name, "imu0");
  EXPECT_EQ(c.sources[0].uri, "replay:a.csv?speed=0") << "a URI's own '=' is no name";
  EXPECT_EQ(c.sources[1].name, "right");
  EXPECT_EQ(c.sources[1].uri, "sim:?chip=bmi160&rate=400");
  EXPECT_EQ(c.sources[2].name, "imu2");
}

TEST(CommandLine, SourceFlagsKeepTheFileSettingsOfTheirName) {
  testing::TempDir dir;
  const auto conf = dir.write("q.toml",
                              "[[source]]\nname = \"left\"\nuri = \"sim:\"\nstate_file = "
                              "\"/tmp/left.json\"\n[[source]]\nname = \"right\"\nuri = \"sim:\"\n");
  CommandLine cli;
  parse_cli(cli, {"--config", conf, "--source", "left=replay:x.csv"});
  const Config c = cli.build();
  ASSERT_EQ(c.sources.size(), 1u) << "the flags replace the file's list";
  EXPECT_EQ(c.sources[0].uri, "replay:x.csv");
  EXPECT_EQ(c.sources[0].state_file, "/tmp/left.json");
}

TEST(CommandLine, BadSourceFlagsNameTheSource) {
  const auto error = [](std::vector<std::string> args) {
    CommandLine cli;
    parse_cli(cli, std::move(args));
    try {
      (void)cli.build();
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error({"--source", "a=sim:", "--source", "a=replay:x"}),
            "--source: the source name 'a' is given twice (each source needs its own)");
  EXPECT_EQ(error({"--source", "sim:", "--source", "imu0=replay:x"}),
            "--source: the source name 'imu0' is given twice (each source needs its own)");
  EXPECT_EQ(error({"--source", "=sim:"}),
            "--source: source name '' is empty (expected NAME=URI, e.g. imu0=sim:)");
  EXPECT_EQ(error({"--source", "front.left=sim:"}),
            "--source: source name 'front.left' has characters not allowed (letters, digits, '_' "
            "and '-' only) (expected NAME=URI, e.g. imu0=sim:)");
  EXPECT_EQ(error({"--source", "front="}), "--source: source 'front' has no URI");
}

}  // namespace
}  // namespace quatd::daemon
