#pragma once
// Sorting 64-bit keys in linear time: least-significant-digit radix sort
// with byte digits, serial and deterministic. The broad phase's pair keys
// (collision_candidates.cpp) have a few significant bits in each of several
// fields, so most of their digits vary and a comparison sort pays
// n log n; a digit that is the same in every key costs one histogram pass
// and no scatter.

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <vector>

namespace finesse {

/// Sorts `keys` ascending; `scratch` is working memory (its contents are
/// lost; kept by the caller so that repeated sorts do not allocate).
inline void radix_sort(std::vector<uint64_t>& keys, std::vector<uint64_t>& scratch)
{
    // Byte digits: their counts fit in 8 KB (L1), against 1 MB for 16-bit
    // ones, which cost more to clear and scan than they save in passes at
    // any size measured here (14k to 1M keys: 1.1 to 2x faster).
    constexpr int DIGITS = 8, BITS = 8;
    constexpr std::size_t BUCKETS = std::size_t{1} << BITS;
    // Below this many keys the histograms cost more than a comparison sort.
    constexpr std::size_t SMALL = 4096;
    if (keys.size() < SMALL || keys.size() > std::numeric_limits<uint32_t>::max()) {
        std::sort(keys.begin(), keys.end());
        return;
    }
    // One pass counts every digit's values.
    std::array<std::array<uint32_t, BUCKETS>, DIGITS> counts{};
    for (const uint64_t key : keys)
        for (int d = 0; d < DIGITS; ++d) ++counts[d][(key >> (d * BITS)) & (BUCKETS - 1)];
    scratch.resize(keys.size());
    for (int d = 0; d < DIGITS; ++d) {
        const uint64_t first = (keys.front() >> (d * BITS)) & (BUCKETS - 1);
        if (counts[d][first] == keys.size()) continue;  // every key has this digit
        uint32_t offset = 0;
        for (std::size_t b = 0; b < BUCKETS; ++b) {
            const uint32_t n = counts[d][b];
            counts[d][b] = offset;
            offset += n;
        }
        for (const uint64_t key : keys) scratch[counts[d][(key >> (d * BITS)) & (BUCKETS - 1)]++] = key;
        keys.swap(scratch);
    }
}

} // namespace finesse
