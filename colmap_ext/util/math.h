#pragma once
// Order statistics shared by every stage.
#include <vector>

namespace deepaat {

// The sample median as every robust scale here uses it: the value of rank
// n / 2 (from 0), so for an even count the upper of the two middle values
// (one nth_element, and always a value of the sample). NaN for no values.
double Median(std::vector<double> values);

}  // namespace deepaat
