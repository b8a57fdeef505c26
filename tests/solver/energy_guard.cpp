#include "geometry/error.hpp"
#include "solver/energy_guard.hpp"
#include "tests/support.hpp"

#include <vector>

using namespace finesse;

namespace {

/// A bowl with its bottom a quarter of the way from x0 to x1 along x: the
/// energy at x0 + s (x1 - x0), summed over the points, is smallest at s = 1/4.
double bowl(std::span<const Vec3> x)
{
    double e = 0;
    for (const Vec3& p : x) e += (p.x() - 0.25) * (p.x() - 0.25);
    return e;
}

} // namespace

TEST_CASE("energy guard: the step is kept when it creates no energy, else shortened to the largest 2^-k that does not")
{
    const std::vector<Vec3> x0 = {Vec3(0, 0, 0), Vec3(0, 1, 0)};
    std::vector<Vec3> x1 = {Vec3(1, 0, 0), Vec3(1, 1, 2)};
    const std::vector<Vec3> response = x1;
    // At x0 the bowl holds 2 * 1/16, at x1 2 * 9/16.
    SUBCASE("below the bound: untouched")
    {
        const EnergyGuardReport r = guard_energy(x0, x1, 2.0, bowl);
        CHECK(r.ran);
        CHECK(r.scale == 1);
        CHECK(r.response_energy == doctest::Approx(2 * 9.0 / 16));
        CHECK(x1 == response);
    }
    SUBCASE("above it: s = 1/2 is the first halving at or below the start's energy")
    {
        const EnergyGuardReport r = guard_energy(x0, x1, bowl(x0), bowl);
        CHECK(r.scale == 0.5);
        CHECK(r.end_energy <= r.start_energy);
        // Every entry moves back along the step, the last one's z too.
        CHECK(x1[0] == Vec3(0.5, 0, 0));
        CHECK(x1[1] == Vec3(0.5, 1, 1));
    }
    SUBCASE("no halving at or below the bound: the step is not taken")
    {
        const EnergyGuardReport r = guard_energy(x0, x1, -1.0, bowl);
        CHECK(r.scale == 0);
        CHECK(x1 == x0);
        CHECK(r.end_energy == bowl(x0));
    }
    SUBCASE("a broken contract throws")
    {
        std::vector<Vec3> shorter = {Vec3::Zero()};
        CHECK_THROWS_AS(guard_energy(x0, shorter, 0.0, bowl), Error);
    }
}
