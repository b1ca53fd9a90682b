// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include "../recording/temp_file.hpp"
#include "quatd/daemon/bias_store.hpp"
#include "quatd/daemon/source_factory.hpp"

namespace quatd::daemon {
namespace {

class NullSource final : public drivers::Source {
 public:
  explicit NullSource(std::string d) : d_(std::move(d)) {}
  [[nodiscard]] std::string describe() const override { return d_; }
  std::optional<std::int64_t> step(std::int64_t, std::vector<drivers::Sample>&) override {
    return std::nullopt;
  }
  [[nodiscard]] drivers::SourceState state() const noexcept override {
    return drivers::SourceState::kEnded;
  }
  [[nodiscard]] std::vector<drivers::Counter> counters() const override { return {}; }

 private:
  std::string d_;
};

TEST(SourceFactory, DispatchesBySchemeWithTheParsedUri) {
  SourceFactory f;
  f.add("alpha", [](const drivers::SourceUri& u, const drivers::Clock&) {
    return std::make_unique<NullSource>("alpha " + u.path + " " + u.text("k", "?"));
  });
  f.add("beta", [](const drivers::SourceUri&, const drivers::Clock&) {
    return std::make_unique<NullSource>("beta");
  });
  const drivers::MonotonicClock clock;
  EXPECT_EQ(f.make(drivers::SourceUri::parse("alpha:/x?k=v"), clock)->describe(), "alpha /x v");
  EXPECT_EQ(f.make(drivers::SourceUri::parse("beta:"), clock)->describe(), "beta");
  EXPECT_EQ(f.schemes(), "alpha, beta");
}

TEST(SourceFactory, UnknownSchemeNamesItAndTheKnownOnes) {
  SourceFactory f;
  f.add("replay", [](const drivers::SourceUri&, const drivers::Clock&) {
    return std::make_unique<NullSource>("r");
  });
  const drivers::MonotonicClock clock;
  try {
    (void)f.make(drivers::SourceUri::parse("seriall:/dev/ttyUSB0"), clock);
    FAIL();
  } catch (const drivers::UriError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("unknown scheme 'seriall'"), std::string::npos) << m;
    EXPECT_NE(m.find("known: replay"), std::string::npos) << m;
  }
}

TEST(BiasStore, RoundTripsAndReportsMalformedFiles) {
  testing::TempDir dir;
  const std::string path = dir.file("bias.json");
  EXPECT_FALSE(load_gyro_bias(path));  // no file yet: nothing saved
  save_gyro_bias(path, {1e-3, -2e-3, 3.5e-4});
  EXPECT_EQ(load_gyro_bias(path), (fusion::Vec3{1e-3, -2e-3, 3.5e-4}));
  for (const char* bad : {"", "{}", R"({"gyro_bias_rad_s":[1,2]})",
                          R"({"gyro_bias_rad_s":["a",0,0]})", R"({"gyro_bias_rad_s":[5,0,0]})"}) {
    const std::string p = dir.write("bad.json", bad);
    try {
      (void)load_gyro_bias(p);
      ADD_FAILURE() << bad;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(save_gyro_bias(dir.file("no/such/dir/bias.json"), {}), std::system_error);
}

TEST(BiasStore, KeepsTheOnlineCalibrationBesideTheBias) {
  testing::TempDir dir;
  const std::string path = dir.file("state.json");
  save_gyro_bias(path, {1e-3, 0.0, 0.0});
  EXPECT_FALSE(load_mag_calibration(path));  // a bias only: no calibration saved
  SavedMagCalibration m;
  m.snapshot.params = {0.01, -0.02, 0.003, -0.004, 0.005, 12.5, -3.25, 40.0, 0.012};
  m.snapshot.offset_var = 0.09;
  m.snapshot.lag_var = 1e-6;
  m.base_hard_iron = {1.0, 2.0, 3.0};
  m.base_soft_iron = fusion::Mat3::from_rows({1.1, 0.01, 0.0}, {0.01, 0.9, 0.0}, {0.0, 0.0, 1.0});
  save_state(path, {1e-3, -2e-3, 3.5e-4}, m);
  EXPECT_EQ(load_gyro_bias(path), (fusion::Vec3{1e-3, -2e-3, 3.5e-4}));
  EXPECT_EQ(load_mag_calibration(path), m);
  const std::string good_rest =
      R"("variances":[0.1,0],"base_hard_iron_uT":[0,0,0],"base_soft_iron":[1,0,0,0,1,0,0,0,1]}})";
  for (const std::string& bad :
       {std::string(R"({"gyro_bias_rad_s":[0,0,0],"mag_calibration":[]})"),
        R"({"gyro_bias_rad_s":[0,0,0],"mag_calibration":{"params":[0,0,0,0,0,0,0,0],)" + good_rest,
        R"({"gyro_bias_rad_s":[0,0,0],"mag_calibration":{"params":[0.9,0,0,0,0,0,0,0,0],)" +
            good_rest,
        R"({"gyro_bias_rad_s":[0,0,0],"mag_calibration":{"params":[0,0,0,0,0,5000,0,0,0],)" +
            good_rest,
        R"({"gyro_bias_rad_s":[0,0,0],"mag_calibration":{"params":[0,0,0,0,0,0,0,0,"x"],)" +
            good_rest,
        std::string(R"({"gyro_bias_rad_s":[0,0,0],"mag_calibration":{"params":[0,0,0,0,0,0,0,0,0],)"
                    R"("variances":[-1,0],"base_hard_iron_uT":[0,0,0],)"
                    R"("base_soft_iron":[1,0,0,0,1,0,0,0,1]}})")}) {
    const std::string p = dir.write("bad.json", bad);
    try {
      (void)load_mag_calibration(p);
      ADD_FAILURE() << bad;
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("bad.json"), std::string::npos) << what;
      EXPECT_NE(what.find("mag_calibration"), std::string::npos) << what;
    }
  }
}

}  // namespace
}  // namespace quatd::daemon
