#include "geometry/radix_sort.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <vector>

using namespace finesse;

TEST_CASE("radix_sort: the order std::sort gives, for sizes around its threshold and keys with constant digits")
{
    std::mt19937_64 random(7);
    std::vector<uint64_t> scratch;
    for (const std::size_t n : {0, 1, 2, 100, 4095, 4096, 4097, 50000}) {
        // Random 64-bit keys, keys shaped like the broad phase's (a kind in
        // the top bits, two 30-bit slots of which few bits vary), and keys
        // that differ in one digit only (the others skipped).
        const auto shaped = [&] {
            return (random() % 5) << 60 | (random() % 700) << 30 | (random() % 700);
        };
        const auto one_digit = [&] { return uint64_t{0xABCD00000000EF01} | (random() % 65536) << 16; };
        for (int kind = 0; kind < 3; ++kind) {
            CAPTURE(n);
            CAPTURE(kind);
            std::vector<uint64_t> keys(n);
            for (uint64_t& k : keys) k = kind == 0 ? random() : kind == 1 ? shaped() : one_digit();
            if (n > 10) keys[n / 2] = keys[n / 3];  // a repeat
            std::vector<uint64_t> expected = keys;
            std::sort(expected.begin(), expected.end());
            radix_sort(keys, scratch);
            CHECK(keys == expected);
        }
    }
}
