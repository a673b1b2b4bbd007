#pragma once
// One exception type for every user-facing failure (bad input, missing file,
// corrupt data). `deepaat` catches it in main, prints "error: <what>" on one
// line and exits non-zero. Messages name the file and the problem.
#include <stdexcept>
#include <string>

namespace deepaat {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace deepaat
