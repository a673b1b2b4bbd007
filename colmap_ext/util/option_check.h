#pragma once
// Options structs check themselves (`void Check() const`, as COLMAP's
// Options::Check): each requirement names the field it is about by its
// address, so that the command line layer, which knows the flag bound to
// that field, can name the flag instead (mapper/cli/option_flags.h). A
// library caller gets the field's own name.
#include <cmath>
#include <sstream>
#include <string>

#include "colmap_ext/util/error.h"

namespace deepaat {

class InvalidOptionError : public Error {
 public:
  InvalidOptionError(const void* field, const std::string& field_name,
                     const std::string& requirement, const std::string& value)
      : Error(Describe(field_name, requirement, value)),
        field_(field),
        requirement_(requirement),
        value_(value) {}

  const void* field() const { return field_; }
  // "must be >= 2 (got 1)": the message without the name.
  std::string Requirement() const { return "must be " + requirement_ + " (got " + value_ + ")"; }

  static std::string Describe(const std::string& name, const std::string& requirement,
                              const std::string& value) {
    return name + " must be " + requirement + " (got " + value + ")";
  }

 private:
  const void* field_;
  std::string requirement_, value_;
};

// Throws InvalidOptionError for `field` unless `ok`. Comparisons written as
// `x > 0` are false for NaN, so a NaN fails every requirement.
template <typename T>
void CheckOption(bool ok, const T& field, const char* field_name, const char* requirement) {
  if (ok) return;
  std::ostringstream value;
  value << field;
  throw InvalidOptionError(&field, field_name, requirement, value.str());
}

inline bool IsFiniteAtLeast(double value, double min) {
  return std::isfinite(value) && value >= min;
}
inline bool IsFiniteAbove(double value, double min) { return std::isfinite(value) && value > min; }

}  // namespace deepaat
