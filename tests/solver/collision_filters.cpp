#include "geometry/distance.hpp"
#include "geometry/random.hpp"
#include "solver/collision_contact.hpp"
#include "solver/collision_filters.hpp"
#include "tests/support.hpp"

#include <cmath>

using namespace finesse;

TEST_CASE("collision filters: a pair proved apart never comes within eta (dense sampling of the exact distance)")
{
    // Random near pairs with random linear motion: whenever a filter claims
    // the pair apart, no sampled time may bring it within eta.
    Random random(11);
    int64_t by_motion = 0, by_plane = 0, sampled_close = 0;
    for (int trial = 0; trial < 20000; ++trial) {
        CAPTURE(trial);
        std::vector<Vec3> x0(4), x1(4);
        const double spread = random.uniform(0.002, 0.02), motion = random.uniform(0.0, 0.01);
        for (int i = 0; i < 4; ++i) {
            x0[i] = random.vec3(-spread, spread);
            x1[i] = x0[i] + random.vec3(-motion, motion);
        }
        if (trial % 3 == 0)  // resting: the vertex just above a flat triangle, sliding
            for (int i = 1; i < 4; ++i) {
                x0[i].z() = 0;
                x1[i].z() = random.uniform(-1e-4, 1e-4);
            }
        const CollisionCandidate c{{0, 1, 2, 3}, trial % 2 == 0, 0.004, 0.004};
        const double eta = 0.002;
        const FilterVerdict verdict = filter_candidate(c, contact_at_t0(c, x0).gap, x0, x1, eta);
        if (verdict == FilterVerdict::MAY_COME_CLOSE) continue;
        (verdict == FilterVerdict::APART_BY_MOTION ? by_motion : by_plane) += 1;
        for (int s = 0; s <= 200; ++s) {
            const double t = s / 200.0;
            std::array<Vec3, 4> p;
            for (int i = 0; i < 4; ++i) p[i] = x0[i] + t * (x1[i] - x0[i]);
            const double d2 = c.vertex_face ? point_triangle_distance(p[0], p[1], p[2], p[3]).squared_distance
                                            : edge_edge_distance(p[0], p[1], p[2], p[3]).squared_distance;
            if (std::sqrt(d2) <= eta) ++sampled_close;
        }
    }
    MESSAGE("apart by motion: " << by_motion << ", by plane: " << by_plane);
    CHECK(sampled_close == 0);
    CHECK(by_motion > 100);
    CHECK(by_plane > 100);
}
