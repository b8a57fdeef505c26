#pragma once
// Helpers shared by the tests.

#include <doctest/doctest.h>

#include <Eigen/Core>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

namespace finesse::test {

/// The external tests' data folder: $FINESSE_DATA if set and not empty
/// (whether or not it exists), else FINESSE_SHARED_DATA_DIR (by default
/// `../shared/data`) if it exists; none: the external tests skip. Pointed at
/// a folder, an external test fails when a file it needs is missing or empty.
std::optional<std::filesystem::path> shared_data();

/// A fresh, empty folder under the system temp dir, removed at exit.
std::filesystem::path temp_dir(const std::string& name);

/// Exact text of a point (hexadecimal doubles), for CAPTURE.
inline std::string show(const Eigen::Vector3d& v)
{
    char buffer[96];
    std::snprintf(buffer, sizeof buffer, "(%a, %a, %a)", v.x(), v.y(), v.z());
    return buffer;
}

/// Finite-difference errors of many cases: each is checked against the
/// tolerance (with the caller's CAPTUREs in scope) and the worst is kept for
/// the closing MESSAGE.
struct WorstErrors {
    double gradient = 0, hessian = 0;
    void check(double gradient_error, double hessian_error, double tolerance)
    {
        CHECK(gradient_error < tolerance);
        CHECK(hessian_error < tolerance);
        gradient = std::max(gradient, gradient_error);
        hessian = std::max(hessian, hessian_error);
    }
};

} // namespace finesse::test

/// In an external test: skip (with a message) when no data folder is given
/// (shared_data()).
#define FINESSE_REQUIRE_SHARED_DATA(var)                                                          \
    const auto var##_opt = ::finesse::test::shared_data();                                        \
    if (!var##_opt) {                                                                             \
        MESSAGE("skipped: FINESSE_DATA not set and no data at " FINESSE_SHARED_DATA_DIR);        \
        return;                                                                                   \
    }                                                                                             \
    const std::filesystem::path var = *var##_opt
