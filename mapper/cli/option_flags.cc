#include "mapper/cli/option_flags.h"

#include <nlohmann/json.hpp>

#include "colmap_ext/util/error.h"

namespace deepaat {

std::string FlagValueJson(bool value) { return value ? "true" : "false"; }
std::string FlagValueJson(const std::string& value) { return nlohmann::json(value).dump(); }

CLI::Option* OptionFlags::AddDeprecatedInverse(const std::string& old_flag,
                                               const std::string& skip_flag, bool* skip) {
  CLI::Option* option = app_->add_option_function<bool>(
      old_flag, [skip](bool on) { *skip = !on; },
      "deprecated: use " + skip_flag + " (inverted: " + old_flag.substr(old_flag.find('.') + 1) +
          " 0 is " + skip_flag + " 1)");
  spellings_[skip].push_back(option);
  return option;
}

void OptionFlags::Check(const std::function<void()>& check) const {
  try {
    check();
  } catch (const InvalidOptionError& error) {
    const auto it = spellings_.find(error.field());
    if (it == spellings_.end()) throw;
    const CLI::Option* given = it->second.front();
    for (const CLI::Option* spelling : it->second) {
      if (spelling->count() > 0) given = spelling;
    }
    throw Error(given->get_name() + " " + error.Requirement());
  }
}

std::vector<std::pair<std::string, std::string>> OptionFlags::Values() const {
  std::vector<std::pair<std::string, std::string>> values;
  for (const auto& [option, value] : values_) {
    values.emplace_back(option->get_name().substr(2), value());  // without the "--"
  }
  return values;
}

CLI::Validator OptionFlags::NameValidator(std::function<void(const std::string&)> parse) {
  return CLI::Validator(
      [parse](std::string& name) {
        try {
          parse(name);
          return std::string();
        } catch (const Error& error) {
          return std::string(error.what());
        }
      },
      "NAME");
}

void OptionFlags::Remember(const void* field, CLI::Option* option,
                           std::function<std::string()> value) {
  std::vector<CLI::Option*>& spellings = spellings_[field];
  spellings.insert(spellings.begin(), option);
  values_.emplace_back(option, std::move(value));
}

std::string LossFunctionTypeName(LossFunctionType type) {
  switch (type) {
    case LossFunctionType::kTrivial:
      return "trivial";
    case LossFunctionType::kHuber:
      return "huber";
    case LossFunctionType::kCauchy:
      return "cauchy";
    case LossFunctionType::kSoftL1:
      return "soft_l1";
  }
  return "";
}

std::string TrustRegionStrategyName(TrustRegionStrategy strategy) {
  return strategy == TrustRegionStrategy::kDogleg ? "dogleg" : "levenberg_marquardt";
}

void AddBundleAdjustmentFlags(OptionFlags* flags, BundleAdjustmentFlagStyle style,
                              BundleAdjustmentOptions* ba) {
  const bool mapper = style == BundleAdjustmentFlagStyle::kMapper;
  // COLMAP's own options, as COLMAP spells them in that command.
  const std::string colmap = mapper ? "--Mapper.ba_" : "--BundleAdjustment.";
  const std::string colmap_global = mapper ? "--Mapper.ba_global_" : "--BundleAdjustment.";
  // Ours, named after their fields.
  const std::string ours = mapper ? "--DeepAAT.ba_" : "--BundleAdjustment.";
  flags->Add(colmap_global + "max_num_iterations", &ba->max_num_iterations,
             "Solver iterations of an adjustment");
  flags->Add(colmap_global + "function_tolerance", &ba->function_tolerance,
             "Ceres' relative cost change stop");
  flags->Add(ours + "gradient_tolerance", &ba->gradient_tolerance, "Ceres' gradient stop");
  flags->Add(ours + "parameter_tolerance", &ba->parameter_tolerance, "Ceres' step size stop");
  flags->Add(colmap + "refine_focal_length", &ba->refine_focal_length, "Refine focal lengths");
  flags->Add(colmap + "refine_principal_point", &ba->refine_principal_point,
             "Refine principal points");
  flags->Add(colmap + "refine_extra_params", &ba->refine_extra_params,
             "Refine distortion parameters");
  flags->AddNamed<LossFunctionType>(ours + "loss_function", &ba->loss_function,
                                    LossFunctionTypeFromName, LossFunctionTypeName,
                                    "trivial, huber, cauchy, soft_l1");
  flags->Add(ours + "loss_scale_px", &ba->loss_scale_px, "Robust loss scale (px)");
  flags->AddDeprecated(ours + "loss_scale", ours + "loss_scale_px", &ba->loss_scale_px);
  flags->AddNamed<TrustRegionStrategy>(
      ours + "trust_region", &ba->trust_region, TrustRegionStrategyFromName,
      TrustRegionStrategyName,
      "dogleg, or levenberg_marquardt (COLMAP's; iterative solves always use it)");
  flags->Add(ours + "rms_tolerance_px", &ba->rms_tolerance_px,
             "px; an adjustment stops when its RMS improves by less (0: Ceres' own stops)");
  if (mapper)
    flags->AddDeprecated(ours + "rms_tolerance", ours + "rms_tolerance_px", &ba->rms_tolerance_px);
  flags->Add(ours + "max_points_per_image", &ba->max_points_per_image,
             "Tracks per image in the joint problem (<= 0: all); the rest are refined alone "
             "with the cameras fixed");
  flags->Add(ours + "max_observations_per_point", &ba->max_observations_per_point,
             "Observations of a point in the joint problem (<= 1: all)");
  flags->Add(ours + "dense_max_images", &ba->dense_max_images,
             "DENSE_SCHUR up to this many images");
  flags->Add(ours + "sparse_max_images", &ba->sparse_max_images,
             "SPARSE_SCHUR up to this many images, then ITERATIVE_SCHUR");
  flags->Add(ours + "print_progress", &ba->print_progress, "Ceres' per-iteration lines");
}

}  // namespace deepaat
