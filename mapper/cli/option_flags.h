#pragma once
// Binds options-struct fields to CLI11 flags and remembers which flag sets
// which field, so that a struct's Check() (colmap_ext/util/option_check.h),
// which names the field, comes out naming the flag; and lists every flag's
// effective value for the run report. One Add*Flags function per options
// struct, shared by the commands that offer it.
#include <CLI/CLI.hpp>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "colmap_ext/util/option_check.h"
#include "mapper/sfm/bundle_adjustment.h"

namespace deepaat {

// Converts a bound value into the JSON text the run report holds.
std::string FlagValueJson(bool value);
std::string FlagValueJson(const std::string& value);
template <typename T>
std::string FlagValueJson(const T& value) {
  std::ostringstream out;
  out.precision(15);
  out << value;
  return out.str();
}

class OptionFlags {
 public:
  explicit OptionFlags(CLI::App* app) : app_(app) {}
  CLI::App* app() const { return app_; }

  // `flag` sets `field` (default shown in -h).
  template <typename T>
  CLI::Option* Add(const std::string& flag, T* field, const std::string& help) {
    CLI::Option* option = app_->add_option(flag, *field, help)->capture_default_str();
    Remember(field, option, [field] { return FlagValueJson(*field); });
    return option;
  }

  // A name-valued flag setting an enum: `from_name` throws deepaat::Error on
  // an unknown name (which CLI11 reports against the flag).
  template <typename T>
  CLI::Option* AddNamed(const std::string& flag, T* field,
                        std::function<T(const std::string&)> from_name,
                        std::function<std::string(T)> name_of, const std::string& help) {
    CLI::Option* option =
        app_->add_option_function<std::string>(
                flag, [field, from_name](const std::string& name) { *field = from_name(name); },
                help)
            ->check(NameValidator([from_name](const std::string& name) { from_name(name); }))
            ->default_str(name_of(*field));
    Remember(field, option, [field, name_of] { return FlagValueJson(name_of(*field)); });
    return option;
  }

  // The old spelling `old_flag` of `flag`, setting the same field.
  template <typename T>
  CLI::Option* AddDeprecated(const std::string& old_flag, const std::string& flag, T* field) {
    CLI::Option* option = app_->add_option(old_flag, *field, "deprecated: use " + flag);
    spellings_[field].push_back(option);
    return option;
  }

  // The old spelling of a skip flag that switched the stage on (1) or off (0).
  CLI::Option* AddDeprecatedInverse(const std::string& old_flag, const std::string& skip_flag,
                                    bool* skip);

  // Runs `check` (Check() of the bound structs); an InvalidOptionError about
  // a bound field becomes a deepaat::Error naming the flag given for it.
  void Check(const std::function<void()>& check) const;

  // Every flag (not the deprecated spellings; without the leading "--") and
  // its value as JSON text, in declaration order.
  std::vector<std::pair<std::string, std::string>> Values() const;

 private:
  static CLI::Validator NameValidator(std::function<void(const std::string&)> parse);
  void Remember(const void* field, CLI::Option* option, std::function<std::string()> value);

  CLI::App* app_;
  std::map<const void*, std::vector<CLI::Option*>> spellings_;  // the flag first
  std::vector<std::pair<CLI::Option*, std::function<std::string()>>> values_;
};

// The BA's flags in one command's spelling: kMapper as COLMAP's mapper names
// them (--Mapper.ba_*) and ours as --DeepAAT.ba_<field>; kBundleAdjuster as
// COLMAP's bundle_adjuster (--BundleAdjustment.<field>). Threads, GPS and
// refined poses are the command's.
enum class BundleAdjustmentFlagStyle { kMapper, kBundleAdjuster };
void AddBundleAdjustmentFlags(OptionFlags* flags, BundleAdjustmentFlagStyle style,
                              BundleAdjustmentOptions* options);

std::string LossFunctionTypeName(LossFunctionType type);
std::string TrustRegionStrategyName(TrustRegionStrategy strategy);

}  // namespace deepaat
