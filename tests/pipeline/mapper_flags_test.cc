// The flags of `deepaat mapper` / `predict` parsed in-process: every
// optional stage has a skip flag, and the old "<= 0 turns it off" spelling
// keeps meaning the same while -h calls it deprecated.
#include "mapper/cli/mapper_flags.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

namespace deepaat {
namespace {

// Parses `deepaat mapper --database_path DB --output_path OUT ARGS...`.
MapperOptions Parse(const std::vector<std::string>& args, MapperMode mode = MapperMode::kMapper) {
  CLI::App app("test", "mapper");
  MapperFlags flags(mode);
  AddMapperFlags(&app, &flags);
  std::vector<std::string> argv = {"--database_path", "db", "--output_path", "out"};
  argv.insert(argv.end(), args.begin(), args.end());
  std::reverse(argv.begin(), argv.end());  // CLI11 takes them last first
  app.parse(argv);
  return ResolveMapperFlags(flags);
}

TEST(MapperFlags, EveryOptionalStageRunsByDefault) {
  const MapperOptions options = Parse({});
  EXPECT_TRUE(options.pose_init.RotationGuardOn());
  EXPECT_TRUE(options.initial.CoarseAdjustmentOn());
  EXPECT_TRUE(options.checks.PairRotationCheckOn());
  EXPECT_FALSE(options.gps_outliers.skip);
}

TEST(MapperFlags, SkipFlagsTurnTheirStageOff) {
  const MapperOptions options =
      Parse({"--DeepAAT.skip_rotation_guard", "1", "--DeepAAT.skip_coarse_adjustment", "1",
             "--DeepAAT.skip_pair_rotation_check", "1", "--DeepAAT.skip_gps_outliers", "1"});
  EXPECT_FALSE(options.pose_init.RotationGuardOn());
  EXPECT_FALSE(options.initial.CoarseAdjustmentOn());
  EXPECT_FALSE(options.checks.PairRotationCheckOn());
  EXPECT_TRUE(options.gps_outliers.skip);
  // Their thresholds stay as given: the skip is the switch.
  EXPECT_EQ(options.pose_init.max_rotation_disagreement_deg, 10.0);
  EXPECT_EQ(options.checks.max_pair_rotation_disagreement_deg, 5.0);
}

TEST(MapperFlags, DeprecatedZeroThresholdsStillTurnTheStageOff) {
  const MapperOptions options =
      Parse({"--DeepAAT.max_rotation_disagreement", "0", "--DeepAAT.max_coarse_rounds", "0",
             "--DeepAAT.max_pair_rotation_disagreement", "-1"});
  EXPECT_FALSE(options.pose_init.RotationGuardOn());
  EXPECT_FALSE(options.initial.CoarseAdjustmentOn());
  EXPECT_FALSE(options.checks.PairRotationCheckOn());
  EXPECT_FALSE(options.pose_init.skip_rotation_guard);
  // A positive threshold with the skip flag at 0 keeps the stage on.
  const MapperOptions on = Parse({"--DeepAAT.max_rotation_disagreement", "7",
                                  "--DeepAAT.skip_rotation_guard", "0"});
  EXPECT_TRUE(on.pose_init.RotationGuardOn());
  EXPECT_EQ(on.pose_init.max_rotation_disagreement_deg, 7.0);
}

TEST(MapperFlags, PredictTrustsTheNetwork) {
  const MapperOptions options = Parse({}, MapperMode::kPredict);
  EXPECT_FALSE(options.pose_init.RotationGuardOn());
  EXPECT_EQ(options.mode, MapperMode::kPredict);
}

TEST(MapperFlags, HelpShowsTheSkipFlagsAndCallsTheOldSpellingDeprecated) {
  CLI::App app("test", "mapper");
  MapperFlags flags(MapperMode::kMapper);
  AddMapperFlags(&app, &flags);
  const std::string help = app.help();
  for (const char* flag : {"--DeepAAT.skip_rotation_guard", "--DeepAAT.skip_coarse_adjustment",
                           "--DeepAAT.skip_pair_rotation_check", "--DeepAAT.skip_gps_outliers"}) {
    EXPECT_NE(help.find(flag), std::string::npos) << flag;
  }
  for (const char* old : {"--DeepAAT.max_rotation_disagreement", "--DeepAAT.max_coarse_rounds",
                          "--DeepAAT.max_pair_rotation_disagreement"}) {
    const size_t at = help.find(old);
    ASSERT_NE(at, std::string::npos) << old;
    const size_t line_end = help.find("--", at + 2);
    EXPECT_NE(help.substr(at, line_end - at).find("deprecated"), std::string::npos) << old;
  }
}

}  // namespace
}  // namespace deepaat
