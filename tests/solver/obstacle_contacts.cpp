#include "solver/obstacle_contacts.hpp"
#include "tests/support.hpp"

#include <cmath>

using namespace finesse;

namespace {

/// A floor of two triangles at height z over [-1, 1]^2.
std::vector<Vec3> floor_at(double z)
{
    return {Vec3(-1, -1, z), Vec3(1, -1, z), Vec3(1, 1, z), Vec3(-1, 1, z)};
}
const std::vector<Tri> FLOOR = {{0, 1, 2}, {0, 2, 3}};

} // namespace

TEST_CASE("obstacle contacts: a vertex landing on a floor gets its plane; leaving, far, pinned or off the floor it gets none")
{
    ObstacleContacts contacts(FLOOR);
    const double dt = 0.02, separation = 0.003;
    const Vec3 g(0, 0, -9.81);
    const std::vector<Vec3> floor = floor_at(0.0);
    // 0: resting 3 mm above; 1: falling onto it at 1 m/s from 2 cm; 2: 3 mm
    // above but leaving at 1 m/s; 3: 10 cm above at rest; 4: resting but
    // pinned; 5: beside the floor.
    const std::vector<Vec3> x{Vec3(0, 0, 0.003), Vec3(0.5, 0, 0.02), Vec3(0, 0.5, 0.003), Vec3(0.2, 0.2, 0.1),
                              Vec3(-0.5, 0, 0.003), Vec3(3, 0, 0.003)};
    const std::vector<Vec3> v{Vec3::Zero(), Vec3(0, 0, -1), Vec3(0, 0, 1), Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
    const std::vector<uint8_t> free{1, 1, 1, 1, 0, 1};
    const std::vector<ContactPlane> planes = contacts.find(x, v, free, floor, floor, dt, g, separation);
    REQUIRE(planes.size() == 2);
    for (const ContactPlane& p : planes) {
        CHECK((p.normal - Vec3::UnitZ()).norm() < 1e-12);
        CHECK(p.offset == doctest::Approx(separation));
    }
    CHECK(planes[0].vertex == 0);
    CHECK(planes[1].vertex == 1);
    CHECK(contacts.trees_built() == 1);

    // Kept while the floor stays; a floor rising 1 cm over the step puts
    // the plane where it ends.
    contacts.find(x, v, free, floor, floor, dt, g, separation);
    CHECK(contacts.trees_built() == 1);
    const std::vector<ContactPlane> rising = contacts.find(x, v, free, floor, floor_at(0.01), dt, g, separation);
    CHECK(contacts.trees_built() == 2);
    REQUIRE(!rising.empty());
    CHECK(rising[0].vertex == 0);
    CHECK(rising[0].offset == doctest::Approx(0.01 + separation));
}

TEST_CASE("obstacle contacts: an obstacle moving into a vertex from beyond the vertex's own reach gets its plane")
{
    // Regression (the stress suite's fast spheres): a vertex at rest 10 cm
    // above a floor that rises 15 cm in the step. Its own reach (twice the
    // separation plus its inertial motion, 1 cm) does not get to the floor
    // where it starts, so the plane was missed and the solve never saw the
    // floor coming: collision handling then moved the struck vertices alone
    // and the 20 m/s sphere stretched the sheet to 1,086 J in one step. The
    // floor's own motion counts now.
    ObstacleContacts contacts(FLOOR);
    const double dt = 0.02, separation = 0.003;
    const Vec3 g(0, 0, -9.81);
    const std::vector<Vec3> x{Vec3(0, 0, 0.1), Vec3(0.5, 0, 0.3)};  // 1: above where the floor ends
    const std::vector<Vec3> v{Vec3::Zero(), Vec3::Zero()};
    const std::vector<uint8_t> free{1, 1};
    const std::vector<ContactPlane> planes = contacts.find(x, v, free, floor_at(0.0), floor_at(0.15), dt, g, separation);
    REQUIRE(planes.size() == 1);
    CHECK(planes[0].vertex == 0);
    CHECK((planes[0].normal - Vec3::UnitZ()).norm() < 1e-12);
    CHECK(planes[0].offset == doctest::Approx(0.15 + separation));
    // A static floor as far away still gives none.
    CHECK(contacts.find(x, v, free, floor_at(0.0), floor_at(0.0), dt, g, separation).empty());
}
