#include "colmap_ext/util/math.h"

#include <algorithm>
#include <limits>

namespace deepaat {

double Median(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto middle = values.begin() + values.size() / 2;
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

}  // namespace deepaat
