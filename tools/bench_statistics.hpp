#pragma once
// Small statistics the benchmark tables share.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace finesse {

/// The median of `values` (0 if there are none).
template <class T>
double median(std::vector<T> values)
{
    if (values.empty()) return 0;
    std::sort(values.begin(), values.end());
    const std::size_t n = values.size();
    return n % 2 ? double(values[n / 2]) : 0.5 * (double(values[n / 2 - 1]) + double(values[n / 2]));
}

} // namespace finesse
