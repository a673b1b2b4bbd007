// The flags of `deepaat mapper` / `predict` parsed in-process: every
// optional stage has a skip flag; every bad value is rejected, naming its
// flag, before the database is read; the old spellings still set the same
// fields; the stages get the shared settings through MapperOptions'
// accessors.
#include "mapper/cli/mapper_flags.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "colmap_ext/util/error.h"
#include "tests/test_util.h"

namespace deepaat {
namespace {

const std::vector<std::string> kPaths = {"--database_path", "db", "--output_path", "."};

// Parses `deepaat mapper --database_path db --output_path . ARGS...` and
// checks the options.
MapperOptions Parse(const std::vector<std::string>& args, MapperMode mode = MapperMode::kMapper) {
  CLI::App app("test", "mapper");
  MapperFlags flags(mode);
  const OptionFlags registry = AddMapperFlags(&app, &flags);
  std::vector<std::string> argv = kPaths;
  argv.insert(argv.end(), args.begin(), args.end());
  int code = 0;
  EXPECT_TRUE(ParseFlags(&app, argv, &code));
  CheckMapperFlags(registry, flags);
  return ResolveMapperFlags(flags);
}

// Every flag's effective value (the run report's "options") after parsing.
std::vector<std::pair<std::string, std::string>> Values(const std::vector<std::string>& args) {
  CLI::App app("test", "mapper");
  MapperFlags flags(MapperMode::kMapper);
  const OptionFlags registry = AddMapperFlags(&app, &flags);
  std::vector<std::string> argv = kPaths;
  argv.insert(argv.end(), args.begin(), args.end());
  int code = 0;
  EXPECT_TRUE(ParseFlags(&app, argv, &code));
  return registry.Values();
}

// The error `deepaat mapper ARGS...` stops with ("" if none).
std::string MapperError(const std::vector<std::string>& args) {
  testing::internal::CaptureStdout();
  std::string message;
  try {
    RunMapperCommand(args, MapperMode::kMapper);
  } catch (const Error& error) {
    message = error.what();
  }
  testing::internal::GetCapturedStdout();
  return message;
}

TEST(MapperFlags, EveryOptionalStageRunsByDefault) {
  const MapperOptions options = Parse({});
  EXPECT_TRUE(options.pose_init.RotationGuardOn());
  EXPECT_TRUE(options.initial.CoarseAdjustmentOn());
  EXPECT_TRUE(options.checks.PairRotationCheckOn());
  EXPECT_FALSE(options.gps_outliers.skip);
  EXPECT_FALSE(options.calibration.skip);
  EXPECT_FALSE(options.skip_gps_prior);
  EXPECT_FALSE(options.skip_outlier_readmission);
  EXPECT_FALSE(options.skip_classical_restart);
}

TEST(MapperFlags, SkipFlagsTurnTheirStageOff) {
  const MapperOptions options =
      Parse({"--DeepAAT.skip_rotation_guard", "1", "--DeepAAT.skip_coarse_adjustment", "1",
             "--DeepAAT.skip_pair_rotation_check", "1", "--DeepAAT.skip_gps_outliers", "1",
             "--DeepAAT.skip_camera_calibration", "1", "--DeepAAT.skip_gps_prior", "1",
             "--DeepAAT.skip_outlier_readmission", "1", "--DeepAAT.skip_classical_restart", "1"});
  EXPECT_FALSE(options.pose_init.RotationGuardOn());
  EXPECT_FALSE(options.initial.CoarseAdjustmentOn());
  EXPECT_FALSE(options.checks.PairRotationCheckOn());
  EXPECT_TRUE(options.gps_outliers.skip);
  EXPECT_TRUE(options.calibration.skip);
  EXPECT_TRUE(options.skip_gps_prior);
  EXPECT_TRUE(options.skip_outlier_readmission);
  EXPECT_TRUE(options.skip_classical_restart);
  // Their thresholds stay as given: the skip is the switch.
  EXPECT_EQ(options.pose_init.max_rotation_disagreement_deg, 10.0);
  EXPECT_EQ(options.checks.max_pair_rotation_disagreement_deg, 5.0);
}

TEST(MapperFlags, AZeroThresholdIsRejectedPointingToTheSkipFlag) {
  EXPECT_EQ(MapperError({"--database_path", "db", "--output_path", ".",
                         "--DeepAAT.max_coarse_rounds", "0"}),
            "--DeepAAT.max_coarse_rounds must be >= 1; skip_coarse_adjustment turns the rounds "
            "off (got 0)");
  // The old spelling is named when it was the one given.
  const std::string old = MapperError(
      {"--database_path", "db", "--output_path", ".", "--DeepAAT.max_rotation_disagreement", "0"});
  EXPECT_EQ(old.rfind("--DeepAAT.max_rotation_disagreement must be", 0), 0u) << old;
  EXPECT_NE(old.find("skip_rotation_guard"), std::string::npos) << old;
  // With the skip flag the threshold is not looked at.
  const MapperOptions skipped = Parse({"--DeepAAT.max_pair_rotation_disagreement_deg", "0",
                                       "--DeepAAT.skip_pair_rotation_check", "1"});
  EXPECT_FALSE(skipped.checks.PairRotationCheckOn());
}

TEST(MapperFlags, PredictTrustsTheNetwork) {
  const MapperOptions options = Parse({}, MapperMode::kPredict);
  EXPECT_FALSE(options.pose_init.RotationGuardOn());
  EXPECT_EQ(options.mode, MapperMode::kPredict);
}

TEST(MapperFlags, ABadValueIsNamedByItsFlagBeforeTheDatabaseIsRead) {
  test::TempDir out;
  const std::string database = out / "no_such.db";
  EXPECT_EQ(MapperError({"--database_path", database, "--output_path", out.path().string(),
                         "--DeepAAT.max_cluster_size", "1"}),
            "--DeepAAT.max_cluster_size must be >= 2 (got 1)");
  // Without the bad value the run gets as far as the database.
  EXPECT_NE(MapperError({"--database_path", database, "--output_path", out.path().string(),
                         "--DeepAAT.pose_init", "gps"})
                .find(database),
            std::string::npos);
}

// Candidate bad values by the flag's type.
std::vector<std::string> BadValuesFor(const CLI::Option& option) {
  const std::string type = option.get_type_name();
  if (type == "INT" || type == "UINT") return {"nan", "-1000000000", "1e12", "x"};
  if (type == "FLOAT") return {"nan", "-1e9", "inf"};
  // Names and paths: an unknown name, a file in a folder that does not exist.
  return {"no_such_name", "/no_such_folder_deepaat/x"};
}

TEST(MapperFlags, EveryFlagRejectsABadValueNamingItBeforeTheDatabaseIsRead) {
  test::TempDir out;
  const std::string database = out / "no_such_folder/database.db";
  CLI::App app("test", "mapper");
  MapperFlags flags(MapperMode::kMapper);
  AddMapperFlags(&app, &flags);
  size_t num_checked = 0;
  for (const CLI::Option* option : app.get_options()) {
    const std::string flag = option->get_name();
    // A switch (no value, e.g. -h) or a bool has no bad value; the database
    // is the control.
    if (option->get_items_expected_max() == 0 || option->get_type_name() == "BOOLEAN" ||
        flag == "--database_path") {
      continue;
    }
    ++num_checked;
    size_t num_rejected = 0;
    for (const std::string& value : BadValuesFor(*option)) {
      std::vector<std::string> args = {"--database_path", database};
      if (flag != "--output_path") args.insert(args.end(), {"--output_path", out.path().string()});
      // No network weights to load for the values the checks let through.
      if (flag != "--DeepAAT.pose_init") args.insert(args.end(), {"--DeepAAT.pose_init", "gps"});
      args.insert(args.end(), {flag, value});
      const std::string error = MapperError(args);
      ASSERT_FALSE(error.empty()) << flag << " " << value;
      if (error.find(database) != std::string::npos) continue;  // accepted: reached the database
      ++num_rejected;
      EXPECT_NE(error.find(flag), std::string::npos) << flag << " " << value << ": " << error;
      EXPECT_EQ(error.find('\n'), std::string::npos) << flag << " " << value << ": " << error;
      EXPECT_EQ(error.find("database"), std::string::npos) << flag << " " << value << ": " << error;
    }
    EXPECT_GE(num_rejected, 1u) << flag << ": no bad value rejected";
    if (option->get_type_name() == "FLOAT") {
      EXPECT_EQ(MapperError({"--database_path", database, "--output_path", out.path().string(),
                             "--DeepAAT.pose_init", "gps", flag, "nan"})
                    .find(flag),
                0u)
          << flag << " takes nan";
    }
  }
  EXPECT_GT(num_checked, 40u);
}

// A value other than the default that the flag's checks accept.
std::string AnotherValue(const std::string& default_value) {
  if (default_value == "false" || default_value == "0") return "1";
  if (default_value == "true") return "0";
  const double value = std::stod(default_value);
  if (value == 0) return "1";
  if (default_value.find_first_of(".e") == std::string::npos) return std::to_string(2 * int(value));
  return std::to_string(2 * value);
}

TEST(MapperFlags, DeprecatedSpellingsSetTheSameField) {
  CLI::App app("test", "mapper");
  MapperFlags flags(MapperMode::kMapper);
  AddMapperFlags(&app, &flags);
  const auto defaults = Values({});
  const std::string marker = "deprecated: use ";
  size_t num_deprecated = 0;
  for (const CLI::Option* option : app.get_options()) {
    const std::string& help = option->get_description();
    if (help.rfind(marker, 0) != 0) continue;
    ++num_deprecated;
    const std::string old_flag = option->get_name();
    const std::string flag =
        help.substr(marker.size(), help.find(' ', marker.size()) - marker.size());
    const bool inverted = help.find("inverted") != std::string::npos;
    const CLI::Option* current = app.get_option(flag);
    const std::string value = AnotherValue(current->get_default_str());
    const std::string old_value = inverted ? (value == "1" ? "0" : "1") : value;
    const auto by_old = Values({old_flag, old_value});
    EXPECT_EQ(by_old, Values({flag, value})) << old_flag << " " << old_value;
    EXPECT_NE(by_old, defaults) << old_flag << " " << old_value << " set nothing";
  }
  // write_rigs_frames, the inverted switches, the renamed thresholds.
  EXPECT_GE(num_deprecated, 15u);
  EXPECT_TRUE(Parse({"--DeepAAT.calibrate_distortion", "0"}).calibration.skip);
  EXPECT_TRUE(Parse({"--DeepAAT.use_gps_prior", "0"}).skip_gps_prior);
  EXPECT_FALSE(Parse({"--DeepAAT.readmit_outliers", "1"}).skip_outlier_readmission);
  EXPECT_EQ(Parse({"--DeepAAT.gps_prior_sigma", "0.5"}).gps_prior_sigma_m, 0.5);
}

TEST(MapperFlags, HelpShowsTheSkipFlagsAndCallsTheOldSpellingsDeprecated) {
  CLI::App app("test", "mapper");
  MapperFlags flags(MapperMode::kMapper);
  AddMapperFlags(&app, &flags);
  const std::string help = app.help();
  for (const char* flag : {"--DeepAAT.skip_rotation_guard", "--DeepAAT.skip_coarse_adjustment",
                           "--DeepAAT.skip_pair_rotation_check", "--DeepAAT.skip_gps_outliers",
                           "--DeepAAT.skip_camera_calibration", "--DeepAAT.skip_classical_restart",
                           "--DeepAAT.skip_outlier_readmission", "--DeepAAT.skip_gps_prior"}) {
    EXPECT_NE(help.find(flag), std::string::npos) << flag;
  }
  for (const char* old :
       {"--DeepAAT.max_rotation_disagreement ", "--DeepAAT.calibrate_distortion",
        "--DeepAAT.restart_classically", "--DeepAAT.readmit_outliers", "--DeepAAT.use_gps_prior",
        "--DeepAAT.gps_prior_sigma ", "--DeepAAT.write_rigs_frames"}) {
    const size_t at = help.find(old);
    ASSERT_NE(at, std::string::npos) << old;
    const size_t line_end = help.find("\n  -", at);
    EXPECT_NE(help.substr(at, line_end - at).find("deprecated: use"), std::string::npos) << old;
  }
}

TEST(MapperFlags, TheReportListsEveryFlagsEffectiveValue) {
  const auto values = Values({"--DeepAAT.max_cluster_size", "60", "--DeepAAT.pose_init", "gps"});
  MapperReport report;
  report.options = values;
  const nlohmann::json json = nlohmann::json::parse(MapperReportJson(report));
  const nlohmann::json& options = json.at("options");
  EXPECT_EQ(options.at("DeepAAT.max_cluster_size"), 60);
  EXPECT_EQ(options.at("DeepAAT.pose_init"), "gps");
  EXPECT_EQ(options.at("DeepAAT.ba_rms_tolerance_px"), 0.01);
  EXPECT_EQ(options.at("DeepAAT.skip_gps_outliers"), false);
  EXPECT_EQ(options.at("Mapper.ba_refine_focal_length"), true);
  EXPECT_EQ(options.size(), values.size());
  EXPECT_FALSE(options.contains("DeepAAT.gps_prior_sigma"));  // deprecated spellings left out
}

TEST(MapperOptionsAccessors, StagesGetTheSharedSettings) {
  MapperOptions options;
  options.num_threads = 3;
  options.gps_prior_sigma_m = 7.0;
  options.refinement.bundle_adjustment.loss_function = LossFunctionType::kHuber;
  options.refinement.bundle_adjustment.refine_principal_point = true;
  options.refinement.bundle_adjustment.sparse_max_images = 123;
  options.pose_init.rotation_averaging.relative_pose.max_pairs_per_image = 9;

  const InitialReconstructionOptions initial = options.InitialReconstruction();
  EXPECT_EQ(initial.triangulation.num_threads, 3);
  EXPECT_EQ(initial.bundle_adjustment.num_threads, 3);
  EXPECT_EQ(initial.bundle_adjustment.gps_sigma_m, 7.0);
  EXPECT_EQ(initial.bundle_adjustment.loss_function, LossFunctionType::kHuber);
  EXPECT_TRUE(initial.bundle_adjustment.refine_principal_point);
  EXPECT_EQ(initial.bundle_adjustment.sparse_max_images, 123);
  // The coarse rounds' own subset and stop.
  EXPECT_EQ(initial.bundle_adjustment.max_points_per_image, 80);
  EXPECT_EQ(initial.bundle_adjustment.rms_tolerance_px, 0.02);

  const GlobalRefinementOptions refinement = options.GlobalRefinement();
  EXPECT_EQ(refinement.triangulation.num_threads, 3);
  EXPECT_EQ(refinement.bundle_adjustment.num_threads, 3);
  EXPECT_EQ(refinement.bundle_adjustment.gps_sigma_m, 7.0);
  EXPECT_EQ(refinement.bundle_adjustment.rms_tolerance_px, 0.01);
  EXPECT_EQ(BundleAdjustmentOptions().rms_tolerance_px, 1e-3);  // a lone adjustment's

  const ImageCheckOptions checks = options.ImageChecks();
  EXPECT_EQ(checks.num_threads, 3);
  EXPECT_EQ(checks.pairs.max_pairs_per_image, 9);
  EXPECT_EQ(options.Calibration().num_threads, 3);
  // The stored stage options are left as they were.
  EXPECT_EQ(options.initial.bundle_adjustment.num_threads, -1);
}

}  // namespace
}  // namespace deepaat
