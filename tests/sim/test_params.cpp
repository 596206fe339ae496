// Plant files: the presets load; missing, unknown, mistyped and non-physical entries are refused
// with the file and the parameter named.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/params.hpp"
#include "sim/plant.hpp"
#include "test_util.hpp"

namespace hddservo::sim {
namespace {

std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "test setup: '" << from << "' not in the preset";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// Loads the hdd preset with one edit; returns the error message ("" if it loaded).
std::string load_error(const std::string& name, const std::string& from, const std::string& to) {
  const std::string text =
      replace_once(test::read_text(std::filesystem::path(HDDSERVO_PRESET_SOURCE_DIR) / "hdd.toml"), from, to);
  const auto path = test::write_temp(name + ".toml", text);
  try {
    load_plant_file(path);
  } catch (const std::runtime_error& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << "message does not name the file: " << message;
    return message;
  }
  return "";
}

// The presets are compiled in (a copied tool finds them): the same parameters as the files.
TEST(PlantFile, CompiledInPresetsAreTheFilesAndEveryPlantArgumentTakesThem) {
  const std::filesystem::path dir(HDDSERVO_PRESET_SOURCE_DIR);
  EXPECT_EQ(preset_names(), (std::vector<std::string>{"classic", "hdd"}));
  for (const auto& name : preset_names()) {
    const PlantParams embedded = load_preset(name);
    const PlantParams file = load_plant_file(dir / (name + ".toml"));
    EXPECT_EQ(embedded.name, file.name);
    EXPECT_EQ(embedded.rigid.inverse_mass_um_per_V_s2, file.rigid.inverse_mass_um_per_V_s2);
    EXPECT_EQ(embedded.friction.sigma0_V_per_um, file.friction.sigma0_V_per_um);
    EXPECT_EQ(embedded.modes.modes.size(), file.modes.modes.size());
    EXPECT_EQ(embedded.sensor.noise_seed, file.sensor.noise_seed);
    EXPECT_EQ(load_plant(name).name, name);  // a preset name
    EXPECT_EQ(load_plant((dir / (name + ".toml")).string()).source, (dir / (name + ".toml")).string());  // a file
  }
  EXPECT_TRUE(names_a_file("./hdd"));
  EXPECT_TRUE(names_a_file("my.toml"));
  EXPECT_FALSE(names_a_file("hdd"));
  try {
    load_plant("hd");
    ADD_FAILURE() << "an unknown preset loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(
        e.what(),
        "plant 'hd' is neither a preset (classic, hdd) nor a plant file (a path with '/' or a name ending in .toml)");
  }
  EXPECT_THROW(load_preset("nope"), std::runtime_error);
}

TEST(PlantFile, PresetsLoadWithTheDocumentedValues) {
  const PlantParams hdd = load_preset("hdd");
  EXPECT_EQ(hdd.name, "hdd");
  EXPECT_DOUBLE_EQ(hdd.rigid.inverse_mass_um_per_V_s2, 4.0968e7);
  EXPECT_TRUE(hdd.friction.enabled);
  EXPECT_TRUE(hdd.modes.enabled);
  ASSERT_EQ(hdd.modes.modes.size(), 4u);
  EXPECT_DOUBLE_EQ(hdd.modes.modes[0].numerator[1], 678.3);
  EXPECT_DOUBLE_EQ(hdd.modes.modes[3].denominator[2], 8.383e9);
  // The presliding corner sqrt(sigma0/m)/(2 pi) is about 200 Hz (DESIGN.md).
  const double corner_Hz =
      std::sqrt(hdd.friction.sigma0_V_per_um * hdd.rigid.inverse_mass_um_per_V_s2) / (2 * std::numbers::pi);
  EXPECT_NEAR(corner_Hz, 200.0, 5.0);
  EXPECT_DOUBLE_EQ(hdd.runout.spindle_rpm, 7200.0);

  const PlantParams classic = load_preset("classic");
  EXPECT_DOUBLE_EQ(classic.rigid.inverse_mass_um_per_V_s2, 1.0);
  EXPECT_DOUBLE_EQ(classic.friction.sigma0_V_per_um, 1e5);
  EXPECT_DOUBLE_EQ(classic.friction.sigma1_V_s_per_um, std::sqrt(1e5));
  EXPECT_DOUBLE_EQ(classic.friction.sigma2_V_s_per_um, 0.4);
  EXPECT_DOUBLE_EQ(classic.friction.fc_V, 1.0);
  EXPECT_DOUBLE_EQ(classic.friction.fs_V, 1.5);
  EXPECT_DOUBLE_EQ(classic.friction.dxs_um_s, 0.001);
  EXPECT_FALSE(classic.modes.enabled);
}

TEST(PlantFile, MissingParameterIsNamed) {
  const std::string message = load_error("missing", "fs = 0.0075", "");
  EXPECT_NE(message.find("missing parameter 'friction.fs'"), std::string::npos) << message;
}

TEST(PlantFile, UnknownParameterIsNamed) {
  const std::string message = load_error("unknown", "fs = 0.0075", "fs = 0.0075\nsigma3 = 1.0");
  EXPECT_NE(message.find("unknown parameter 'friction.sigma3'"), std::string::npos) << message;
}

TEST(PlantFile, StaticBelowCoulombIsRefused) {
  const std::string message = load_error("fs_below_fc", "fs = 0.0075", "fs = 0.001");
  EXPECT_NE(message.find("friction.fs"), std::string::npos) << message;
  EXPECT_NE(message.find("friction.fc"), std::string::npos) << message;
}

TEST(PlantFile, NegativeSigmaIsRefused) {
  const std::string message = load_error("negative_sigma", "sigma1 = 3.085389e-5", "sigma1 = -3.0e-5");
  EXPECT_NE(message.find("friction.sigma1"), std::string::npos) << message;
  EXPECT_NE(message.find(">= 0"), std::string::npos) << message;
}

TEST(PlantFile, NonPositiveMassIsRefused) {
  EXPECT_NE(load_error("zero_inverse_m", "inverse_m = 4.0968e7", "inverse_m = 0.0").find("rigid_body.inverse_m"),
            std::string::npos);
  EXPECT_NE(load_error("negative_m", "inverse_m = 4.0968e7", "m = -1.0").find("rigid_body.m"), std::string::npos);
}

TEST(PlantFile, NonFiniteNumbersAreRefused) {
  EXPECT_NE(load_error("nan", "sigma0 = 0.039", "sigma0 = nan").find("friction.sigma0"), std::string::npos);
  EXPECT_NE(load_error("inf", "dxs = 100.0", "dxs = inf").find("not finite"), std::string::npos);
  EXPECT_NE(load_error("nan_mode", "numerator = [0.9321, 678.3, 1.184e9]", "numerator = [0.9321, nan, 1.184e9]")
                .find("modes.mode[0].numerator[1]"),
            std::string::npos);
}

TEST(PlantFile, WrongTypeAndUnstableModeAreRefused) {
  EXPECT_NE(load_error("string_number", "sigma0 = 0.039", "sigma0 = \"0.039\"").find("must be a number"),
            std::string::npos);
  EXPECT_NE(load_error("unstable_mode", "denominator = [1.0, 2053.0, 1.184e9]", "denominator = [1.0, -2053.0, 1.184e9]")
                .find("modes.mode[0]"),
            std::string::npos);
}

TEST(PlantFile, SyntaxErrorNamesTheLine) {
  const std::string message = load_error("syntax", "sigma0 = 0.039", "sigma0 = = 0.039");
  EXPECT_NE(message.find("line "), std::string::npos) << message;
}

TEST(PlantFile, MissingFileIsNamed) {
  try {
    load_plant_file("/nonexistent/plant.toml");
    FAIL() << "no exception";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/plant.toml"), std::string::npos);
  }
}

TEST(PlantFile, EditedInCodeIsValidatedToo) {
  PlantParams p = load_preset("hdd");
  p.friction.sigma2_V_s_per_um = std::nan("");
  EXPECT_THROW(Plant plant(p), std::runtime_error);
  p = load_preset("hdd");
  p.rigid.inverse_mass_um_per_V_s2 = -1.0;
  EXPECT_THROW(validate(p), std::runtime_error);
}

}  // namespace
}  // namespace hddservo::sim
