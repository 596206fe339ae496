// Host tools' inputs: parameter files and CSVs are accepted exactly, and every bad one is
// rejected with the file and line named and nothing applied.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <unistd.h>

#include "app/servo_loop.hpp"
#include "hostlib/cli.hpp"
#include "hostlib/csv.hpp"
#include "hostlib/number.hpp"
#include "hostlib/output_file.hpp"
#include "hostlib/param_file.hpp"
#include "hostlib/param_units.hpp"
#include "loop/metrics.hpp"
#include "loop/trajectory.hpp"
#include "params/scenarios.hpp"
#include "replay.hpp"

namespace {
using namespace hddservo;
using params::ParamId;

std::string error_of(const std::string& text) {
  try {
    hostlib::parse_param_text(text, "gains.toml", params::default_params());
  } catch (const hostlib::ParamFileError& e) {
    return e.what();
  }
  return "";
}

TEST(ParamFile, AppliesUserUnitsAndNames) {
  const auto set = hostlib::parse_param_text("controller = \"pid\"\nnn_lambda = 600\nnn_k = 5e-5\n", "gains.toml",
                                             params::default_params());
  EXPECT_EQ(set.get<ParamId::controller>(), 1);
  EXPECT_EQ(set.get<ParamId::nn_lambda>(), 600 << 16);
  EXPECT_NEAR(std::ldexp(set.get<ParamId::nn_k>(), -38), 5e-5, 1e-11);
  EXPECT_EQ(set.get<ParamId::pid_kp>(), params::default_params().get<ParamId::pid_kp>());
}

TEST(ParamFile, RoundTripsThroughItsOwnFormat) {
  auto set = params::default_params();
  params::apply_scenario(set, params::Scenario::step5);
  const std::string text = hostlib::format_param_file(set);
  EXPECT_EQ(hostlib::parse_param_text(text, "saved.toml", params::default_params()), set);
}

TEST(ParamFile, BadFilesNameFileLineAndParameter) {
  EXPECT_EQ(error_of("nn_lambda = 595\nnn_lamda = 3\n"),
            "gains.toml:2: unknown parameter 'nn_lamda' (did you mean 'nn_lambda'?)");
  EXPECT_NE(error_of("\n\nnn_k = 1.0\n").find("gains.toml:3: nn_k: 1 is outside [0, 0.0078] V*s/um"), std::string::npos)
      << error_of("\n\nnn_k = 1.0\n");
  EXPECT_NE(error_of("controller = \"fast\"\n").find("gains.toml:1: controller: 'fast' is not a valid choice"),
            std::string::npos);
  EXPECT_NE(error_of("rbf_nx = 2.5\n").find("gains.toml:1: rbf_nx"), std::string::npos);
  EXPECT_NE(error_of("nn_k = [1, 2]\n").find("gains.toml:1: nn_k: expected a number"), std::string::npos);
  EXPECT_NE(error_of("nn_k = \n").find("gains.toml:1:"), std::string::npos);  // TOML syntax
  EXPECT_NE(error_of("nn_k = nan\n").find("not a finite number"), std::string::npos);
  // Each value in range but the leakage T gamma sigma_w = 70 would not contract.
  EXPECT_NE(
      error_of("nn_gamma = 100\nnn_sigma_w = 7000\n").find("gains.toml:2: nn_sigma_w: parameter set is inconsistent"),
      std::string::npos)
      << error_of("nn_gamma = 100\nnn_sigma_w = 7000\n");
}

TEST(Csv, BadRowsNameTheirLine) {
  const auto err = [](const std::string& text) {
    try {
      hostlib::parse_csv(text, "in.csv");
    } catch (const hostlib::CsvError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(err("adc_counts\n1\n2\nx\n"), "in.csv:4: column 'adc_counts': 'x' is not a number");
  EXPECT_EQ(err("a,b\n1,2\n3\n"), "in.csv:3: 1 fields, the header has 2");
  EXPECT_EQ(err("a\n1\nnan\n"), "in.csv:3: column 'a': 'nan' is not finite");
  EXPECT_EQ(err("a\n1\n1e999\n"), "in.csv:3: column 'a': '1e999' is not a number");
  EXPECT_EQ(err("a\n1.5.2\n"), "in.csv:2: column 'a': '1.5.2' is not a number");
  EXPECT_EQ(err("# only a comment\n"), "in.csv: empty file (no header row)");
  EXPECT_EQ(err("adc_counts\n"), "in.csv: no data rows after the header (line 1)");
  const auto t = hostlib::parse_csv("# recorded 2026-12-13\nadc_counts\n\n5\n-7\n", "in.csv");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.line_numbers[1], 5u);
}

// One reading of a number for every tool (hostlib/number.hpp): servoctl's values, can-bus-load's
// rates, CSV fields and parameter files all go through it.
TEST(Numbers, OneReadingForEveryTool) {
  EXPECT_EQ(hostlib::parse_number("2.5e-3"), 2.5e-3);
  EXPECT_EQ(hostlib::parse_number("+7"), 7.0);  // as spreadsheets write it
  EXPECT_EQ(hostlib::parse_number("-0.25"), -0.25);
  for (const char* bad : {"", " 1", "1 ", "++1", "+-1", "1.5.2", "0x10", "1e999", "one", "+"})
    EXPECT_FALSE(hostlib::parse_number(bad).has_value()) << "'" << bad << "'";
  const auto rate = hostlib::parse_leading_number("500k");
  ASSERT_TRUE(rate.has_value());
  EXPECT_EQ(rate->value, 500.0);
  EXPECT_EQ(rate->length, 3u);
  EXPECT_FALSE(hostlib::parse_leading_number("k500").has_value());
}

TEST(Replay, IsBitExactWithServoLoopAndRejectsFractionalCounts) {
  auto set = params::default_params();
  params::apply_scenario(set, params::Scenario::sine200);
  std::vector<std::int32_t> counts;
  for (int k = 0; k < 3000; ++k) counts.push_back(static_cast<std::int32_t>(std::lround(400 * std::sin(k * 0.01))));
  const auto result = replay::run_replay(set, counts, replay::ReplayOptions{true});
  app::ServoLoop loop;
  ASSERT_EQ(loop.stage(set).status, params::ParamStatus::ok);
  for (std::size_t k = 0; k < counts.size(); ++k)
    ASSERT_EQ(result.samples[k].record.dac_counts, loop.step(counts[k])) << k;
  EXPECT_LT(result.max_twin_difference_V, 5.0 / 32768);

  const auto table = hostlib::parse_csv("adc_counts\n1\n2.5\n", "rec.csv");
  EXPECT_THROW(replay::adc_counts_from(table, set), hostlib::CsvError);
  // Positions beyond the sensor's +-80 um read the ADC's rails, as the converter would.
  const auto positions = hostlib::parse_csv("x_um\n0.0024414\n-80\n100\n", "pos.csv");
  EXPECT_EQ(replay::adc_counts_from(positions, set), (std::vector<std::int32_t>{1, -32768, 32767}));
}

TEST(Replay, CountsOutsideTheSixteenBitAdcAreRefusedWithTheirLine) {
  const auto set = params::default_params();
  const auto err = [&](const std::string& text) {
    try {
      replay::adc_counts_from(hostlib::parse_csv(text, "rec.csv"), set);
    } catch (const hostlib::CsvError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(err("adc_counts\n0\n70000\n"),
            "rec.csv:3: adc_counts: 70000 is outside the 16-bit ADC's range [-32768, 32767]");
  EXPECT_EQ(err("adc_counts\n-32769\n"),
            "rec.csv:2: adc_counts: -32769 is outside the 16-bit ADC's range [-32768, 32767]");
  EXPECT_EQ(err("adc_counts\n-32768\n32767\n"), "");
}

// servo-replay's output is the firmware record: servo-report's reader takes it, sample for sample.
TEST(Replay, OutputReadsBackAsTheFirmwareRecord) {
  auto set = params::default_params();
  params::apply_scenario(set, params::Scenario::step5);
  std::vector<std::int32_t> counts;
  for (int k = 0; k < 500; ++k) counts.push_back(k % 7 * 3 - 9);
  const auto result = replay::run_replay(set, counts, replay::ReplayOptions{true});
  const auto dir = std::filesystem::temp_directory_path() / ("replay_read_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  hostlib::write_file_atomically(dir / "signals.csv", replay::to_csv(result));
  const auto back = loop::read_firmware_csv((dir / "signals.csv").string());
  std::filesystem::remove_all(dir);
  ASSERT_EQ(back.size(), counts.size());
  for (std::size_t k = 0; k < back.size(); ++k) {
    const auto& a = back[k].record;
    const auto& b = result.samples[k].record;
    ASSERT_EQ(a.index, b.index);
    ASSERT_EQ(a.dac_counts, b.dac_counts) << k;
    ASSERT_EQ(a.u.raw, b.u.raw) << k;
    ASSERT_EQ(a.e.raw, b.e.raw) << k;
    ASSERT_EQ(a.ref.ddx_d.raw, b.ref.ddx_d.raw) << k;
    ASSERT_EQ(back[k].sigma_hat, result.samples[k].sigma_hat) << k;
  }
  const auto m = loop::compute_metrics(back, loop::MetricOptions{0.0, 0.05});
  EXPECT_GT(m.rms_command_V, 0.0);
}

TEST(Metrics, ATransientOutsideTheRunIsRefused) {
  std::vector<loop::FirmwareSample> run(1000);  // 0.1 s
  for (std::size_t k = 0; k < run.size(); ++k) run[k].record.index = static_cast<std::uint32_t>(k);
  EXPECT_NO_THROW(loop::compute_metrics(run, {0.0999, 0.05}));
  const auto message = [&](double transient_s) {
    try {
      loop::compute_metrics(run, {transient_s, 0.05});
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message(-1), "transient -1 s: must be 0 s or more");  // was cast to size_t
  EXPECT_EQ(message(0.1),
            "transient 0.1 s: not inside the run (1000 samples, 0.1000 s): no samples left for the metrics");
  EXPECT_NE(message(5), "");
  EXPECT_THROW(loop::compute_metrics({}, {0.0, 0.05}), std::invalid_argument);  // an empty run
}

TEST(UserValues, ChoicesAreAcceptedByName) {
  const auto controller = *params::index_of(ParamId::controller);
  EXPECT_EQ(hostlib::parse_user_value(controller, "pid").raw, 1);
  EXPECT_EQ(hostlib::parse_user_value(controller, "2").raw, 2);
  EXPECT_EQ(hostlib::parse_user_value(controller, "pid_dob").raw, 4);
  EXPECT_EQ(hostlib::parse_user_value(controller, "fast").error,
            "controller: 'fast' is not one of its choices (off | pid | nn | pid_ff | pid_dob)");
  const auto kp = *params::index_of(ParamId::pid_kp);
  EXPECT_EQ(hostlib::parse_user_value(kp, "pid").error, "pid_kp: 'pid' is not a number");
  EXPECT_EQ(hostlib::enum_choices(*params::index_of(ParamId::ref_type)), "constant | sine | square");
  const auto set = hostlib::apply_settings(params::default_params(), {"controller=pid", "nn_k=5e-5"});
  EXPECT_EQ(set.get<ParamId::controller>(), 1);
  EXPECT_THROW(hostlib::apply_settings(params::default_params(), {"controller"}), hostlib::ParamFileError);
  EXPECT_THROW(hostlib::apply_scenario_name(params::default_params(), "sine300"), hostlib::ParamFileError);
}

TEST(ParamTable, ListsEveryParameterWithUnitRangeAndDefault) {
  const std::string table = replay::parameter_table();
  for (const auto& p : params::kParamTable)
    EXPECT_NE(table.find(std::string(p.name) + " "), std::string::npos) << p.name;
  EXPECT_NE(table.find("off | pid | nn"), std::string::npos) << table;
  EXPECT_NE(table.find("V*s/um"), std::string::npos) << table;
  EXPECT_NE(table.find("[0, 0.0078"), std::string::npos) << table;  // nn_k's range
}

TEST(ExitCodes, EachOutcomeHasItsCode) {
  const auto status_of = [](auto thrower) {
    try {
      thrower();
    } catch (...) {
      return hostlib::exit_code_for_current_exception("test");
    }
    return -1;
  };
  EXPECT_EQ(status_of([] { throw hostlib::Refused("locked"); }), 1);
  EXPECT_EQ(status_of([] { throw std::invalid_argument("bad"); }), 2);
  EXPECT_EQ(status_of([] { throw hostlib::CsvError("in.csv:3: bad"); }), 2);
  EXPECT_EQ(status_of([] { throw hostlib::NoAnswer("silent"); }), 3);
  EXPECT_EQ(status_of([] { throw hostlib::NoCan("no vcan0"); }), 4);
  EXPECT_EQ(status_of([] { throw hostlib::DataLost("gaps"); }), 5);
  const std::string footer = hostlib::exit_codes_help();
  for (const char* code : {"0 ok", "1 refused", "2 bad input", "3 no answer", "4 no CAN", "5 data lost"})
    EXPECT_NE(footer.find(code), std::string::npos) << code;
}

TEST(ReplayTool, MalformedInputExitsWithTwoAndNamesTheLine) {
  const auto dir = std::filesystem::temp_directory_path() / ("replay_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "in.csv") << "adc_counts\n0\n1\nbogus\n";
  const std::string out = (dir / "out.csv").string();
  const std::string cmd = std::string(SERVO_REPLAY_EXE) + " --input " + (dir / "in.csv").string() + " --out " + out +
                          " 2>" + (dir / "err.txt").string();
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  std::ifstream err(dir / "err.txt");
  const std::string message((std::istreambuf_iterator<char>(err)), std::istreambuf_iterator<char>());
  EXPECT_NE(message.find("in.csv:4: column 'adc_counts': 'bogus' is not a number"), std::string::npos) << message;
  EXPECT_FALSE(std::filesystem::exists(out));  // nothing half-written

  std::ofstream(dir / "good.csv") << "adc_counts\n0\n10\n20\n";
  const std::string ok = std::string(SERVO_REPLAY_EXE) + " --input " + (dir / "good.csv").string() + " --out " + out +
                         " --controller pid --scenario step0.5 2>/dev/null";
  EXPECT_EQ(std::system(ok.c_str()), 0);
  const auto table = hostlib::read_csv(out);
  EXPECT_EQ(table.rows.size(), 3u);
  EXPECT_TRUE(table.has_column("u_V"));
  std::filesystem::remove_all(dir);
}

}  // namespace
