#include "dch/convexify.hpp"

#include "dch/esef.hpp"
#include "dch/intersection_analysis.hpp"
#include "tests/dch/analysis_checks.hpp"
#include "dch/uv_operations.hpp"
#include "geometry/predicates.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <numbers>

using namespace finesse;

namespace {

/// A flat disc: a centre (uv vertex 0) and a ring of six, a pinwheel: tips
/// at radius 1 every 120 degrees, each followed (counter-clockwise) by a
/// vertex at radius `inner`, `turn` radians further (inner 1, turn 60
/// degrees: a regular hexagon). With inner 0.3 and turn 0.3 rad no ring
/// vertex sees the whole ring, so no pull of the centre passes the TIT.
/// An outer ring of six at radius 2 behind it; uv = world x, y.
Mesh pinwheel(double inner, double turn)
{
    Mesh mesh;
    const auto add = [&](double r, double angle) {
        const Vec2 p(r * std::cos(angle), r * std::sin(angle));
        mesh.x.emplace_back(p.x(), p.y(), 0);
        mesh.uv_original.push_back(p);
        mesh.uv_current.push_back(p);
    };
    const auto angle = [&](int k) { return (k / 2) * 2 * std::numbers::pi / 3 + (k % 2) * turn; };
    add(0, 0);
    for (int k = 0; k < 6; ++k) add(k % 2 == 0 ? 1 : inner, angle(k));
    for (int k = 0; k < 6; ++k) add(2, angle(k));
    for (int k = 0; k < 6; ++k) {
        const int32_t a = 1 + k, b = 1 + (k + 1) % 6, oa = 7 + k, ob = 7 + (k + 1) % 6;
        for (const Tri& t : {Tri{0, a, b}, Tri{a, oa, ob}, Tri{a, ob, b}}) {
            mesh.triangles.push_back(t);
            mesh.uv_triangles.push_back(t);
        }
    }
    mesh.has_design_uv = true;
    return mesh;
}

std::vector<std::vector<int32_t>> triangles_of_uv_vertices(const Mesh& mesh)
{
    std::vector<std::vector<int32_t>> out(mesh.uv_original.size());
    for (int32_t t = 0; t < mesh.triangle_count(); ++t)
        for (const int32_t u : mesh.uv_triangles[t]) out[u].push_back(t);
    return out;
}

} // namespace

TEST_CASE("convexify: a pinwheel fan that no neighbour's pull passes becomes convex, and then every one does")
{
    Mesh mesh = pinwheel(0.3, 0.3);
    const Topology topology = Topology::build(mesh);
    const auto triangles = triangles_of_uv_vertices(mesh);
    const int32_t centre[] = {0};
    for (int32_t n = 1; n <= 6; ++n) REQUIRE_FALSE(passes_tit(mesh, triangles, centre, n));

    const auto moves = convexify_fan(mesh, topology, 0);
    REQUIRE(moves.has_value());
    REQUIRE(moves->size() == 3);  // the three inner vertices
    for (const CompanionMove& m : *moves) {
        CHECK(m.uv % 2 == 0);  // uv 2, 4, 6: the vertices at radius 0.3
        CHECK(m.whole);
        // Outward, along the ray from the centre.
        CHECK((m.direction - mesh.uv_original[m.uv].normalized()).norm() < 1e-12);
        mesh.uv_current[m.uv] = mesh.uv_original[m.uv] + m.length * m.direction;
    }
    // Convex: the ring turns the fan's way at every vertex (it turned the
    // other way at the moved ones).
    for (int k = 0; k < 6; ++k) {
        const auto turn = [&](const std::vector<Vec2>& uv) {
            return orient2d(uv[1 + (k + 5) % 6], uv[1 + k], uv[1 + (k + 1) % 6]);
        };
        CHECK(turn(mesh.uv_current) == Sign::POSITIVE);
        CHECK((turn(mesh.uv_original) == Sign::POSITIVE) == (k % 2 == 0));
    }
    for (int32_t n = 1; n <= 6; ++n) CHECK(passes_tit(mesh, triangles, centre, n));

    // A convex fan needs no move; an open fan has no convexification.
    const Mesh round = pinwheel(1.0, std::numbers::pi / 3);
    const auto none = convexify_fan(round, Topology::build(round), 0);
    REQUIRE(none.has_value());
    CHECK(none->empty());
    CHECK_FALSE(convexify_fan(mesh, topology, 1).has_value());
}

TEST_CASE("ESEF convexifies the stuck fan of its last red vertex, pulls it, and brings the fan home")
{
    Mesh mesh = pinwheel(0.3, 0.3);
    const Topology topology = Topology::build(mesh);
    const IntersectionAnalysis red = test::colored(mesh, topology, {0}, {0});
    const IntersectionAnalysis green = test::colored(mesh, topology, {}, {});

    EsefOptions options;
    options.max_lag = std::numeric_limits<double>::infinity();
    Esef esef(mesh, topology, options);
    const auto apply = [&](const std::vector<std::pair<int32_t, Vec2>>& edits) {
        for (const auto& [u, uv] : edits) mesh.uv_current[u] = uv;
    };
    EsefReport first;
    apply(esef.update_uv(mesh, red, first));
    CHECK(first.no_target == 1);
    CHECK(first.convexifications == 1);
    CHECK(first.pulls == 1);
    CHECK(mesh.uv_current[0] != mesh.uv_original[0]);          // the centre is pulled
    for (const int32_t inner : {2, 4, 6}) CHECK(mesh.uv_current[inner].norm() > 0.5);  // moved out: its fan is convex

    // The next step repeats the pull (no second convexification).
    EsefReport second;
    apply(esef.update_uv(mesh, red, second));
    CHECK(second.convexifications == 0);
    CHECK(second.pulls == 1);
    for (const int32_t inner : {2, 4, 6}) CHECK(mesh.uv_current[inner].norm() > 0.5);

    // Green: the revokes bring the centre and the fan home. The operation
    // started at step 1 and its subject is first found green at step 3.
    CHECK(second.turned_green == 0);
    for (int step = 0; step < 40 && !esef.idle(); ++step) {
        EsefReport r;
        apply(esef.update_uv(mesh, green, r));
        CHECK(r.turned_green == (step == 0 ? 1 : 0));
        CHECK(r.steps_to_green == (step == 0 ? 2 : 0));
    }
    CHECK(esef.idle());
    CHECK(mesh.uv_current == mesh.uv_original);
}
