// `deepaat train --train DIR... --val DIR... --output_path FILE.weights`:
// trains the DeepAAT network on blocks (DIR/database.db + DIR/reference/).
// Part of the torch module: `deepaat` reaches it through TorchModule::run_train.
#include "network/train_command.h"

#include <CLI/CLI.hpp>

#include "colmap_ext/util/error.h"
#include "network/training.h"

namespace deepaat {

int RunTrainCommand(int argc, char** argv) {
  TrainOptions options;
  CLI::App app("Trains the DeepAAT network on blocks DIR/{database.db,reference/}", "train");
  app.add_option("--train", options.train_dirs, "Training blocks")->required()->expected(1, -1);
  app.add_option("--val", options.val_dirs, "Validation blocks")->expected(1, -1);
  app.add_option("--output_path", options.output_path, "Weights file to write")->required();
  app.add_option("--checkpoint", options.checkpoint_path,
                 "Checkpoint file (default OUTPUT_PATH.ckpt; also .adam and .json beside it)");
  app.add_flag("--resume", options.resume, "Continue from the checkpoint");
  app.add_option("--init_weights", options.init_weights,
                 "Start from this weights file: every tensor whose name and shape match "
                 "(fine-tuning; ignored with --resume)");
  app.add_option("--num_steps", options.num_steps, "Optimisation steps (one cluster each)")
      ->check(CLI::PositiveNumber);
  app.add_option("--lr", options.lr, "Adam learning rate")->check(CLI::PositiveNumber);
  app.add_option("--lr_decay", options.lr_decay, "Exponential decay factor per --lr_decay_steps")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--lr_decay_steps", options.lr_decay_steps, "Steps per decay factor")
      ->check(CLI::PositiveNumber);
  app.add_option("--min_images", options.sample.min_images, "N_min images per sample")
      ->check(CLI::PositiveNumber);
  app.add_option("--max_images", options.sample.max_images, "N_max images per sample")
      ->check(CLI::PositiveNumber);
  app.add_option("--max_tracks_per_sample", options.sample.max_tracks,
                 "Random subset of tracks per sample (0 = all)");
  app.add_option("--turn_about_vertical", options.sample.turn_about_vertical,
                 "Turn each sample's world by a random heading (1) or not (0)");
  app.add_option("--measurement_noise", options.measurement_noise,
                 "Gaussian sigma added to the K^-1 coordinates");
  app.add_option("--val_every", options.val_every, "Validate every K steps")
      ->check(CLI::PositiveNumber);
  app.add_option("--num_val_samples", options.num_val_samples, "Fixed validation clusters");
  app.add_option("--num_threads", options.num_threads, "Torch threads")->check(CLI::PositiveNumber);
  app.add_option("--seed", options.seed, "Random seed");
  app.add_option("--width", options.model.width, "Encoder width")->check(CLI::Range(2, 4096));
  app.add_option("--depth", options.model.depth, "Residual PEL blocks")->check(CLI::Range(1, 64));
  app.add_option("--pe_levels", options.model.pe_levels, "Positional encoding order L")
      ->check(CLI::Range(0, 16));
  app.add_option("--use_gps", options.model.use_gps, "GPS input (0: ablation without it)");
  app.add_option("--use_descriptors", options.model.use_descriptors,
                 "SIFT descriptor input (0: ablation without it)");
  app.add_option("--use_view_geometry", options.model.use_view_geometry,
                 "View-geometry input features (0: the paper's inputs only)");
  app.add_option("--camera_moments", options.model.camera_moments,
                 "Rotation head also sees each camera's mean keypoint and ground vector (1) or "
                 "not (0)");
  std::string rotation_output = RotationOutputName(options.model.rotation_output);
  app.add_option("--rotation_output", rotation_output,
                 "Rotation head: quaternion, or 6d (two columns of R, Gram-Schmidt)")
      ->check(CLI::IsMember({"quaternion", "6d"}));
  app.add_option("--outlier_weight", options.loss.outlier,
                 "Weight of the outlier BCE term (0: ablation without the outlier head)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--rotation_weight", options.loss.rotation, "Weight of the rotation term")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--position_weight", options.loss.position, "Weight of the position term (metres)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--min_num_matches", options.block.min_num_matches,
                 "Mapper.min_num_matches for the blocks' tracks");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return app.exit(error);
  }
  options.model.rotation_output = RotationOutputFromName(rotation_output, "train");
  if (options.sample.min_images > options.sample.max_images) {
    throw Error("train: --min_images is larger than --max_images");
  }
  Train(options);
  return 0;
}

}  // namespace deepaat
