#include "geometry/point_in_surface.hpp"

#include "geometry/generate.hpp"
#include "geometry/random.hpp"
#include "tests/support.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

using namespace finesse;

namespace {

/// The winding number of the surface about p (Van Oosterom and Strackee's
/// solid angle of each triangle, summed, over 4 pi): an independent oracle,
/// in floating point, for points not close to the surface.
double winding_number(const Vec3& p, const std::vector<Vec3>& x, const std::vector<Tri>& triangles)
{
    double total = 0;
    for (const Tri& t : triangles) {
        const Vec3 a = x[t[0]] - p, b = x[t[1]] - p, c = x[t[2]] - p;
        const double la = a.norm(), lb = b.norm(), lc = c.norm();
        const double numerator = a.dot(b.cross(c));
        const double denominator = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        total += 2 * std::atan2(numerator, denominator);
    }
    return total / (4 * std::numbers::pi);
}

/// The unit cube [0, 1]^3 as 12 triangles; each face's diagonal runs
/// through its centre, so a ray from the cube's centre along an axis meets
/// it on an edge.
Mesh unit_cube()
{
    Mesh m;
    for (int k = 0; k < 8; ++k) m.x.emplace_back(k & 1, (k >> 1) & 1, (k >> 2) & 1);
    const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : quads) {
        m.triangles.push_back({q[0], q[1], q[2]});
        m.triangles.push_back({q[0], q[2], q[3]});
    }
    return m;
}

} // namespace

TEST_CASE("point_in_surface: closed means every edge in an even number of triangles")
{
    const Mesh sphere = generate_uv_sphere(0.3, 6, 8, Vec3::Zero());
    CHECK(is_closed_surface(sphere.triangles));
    CHECK(is_closed_surface(unit_cube().triangles));
    CHECK(is_closed_surface(std::vector<Tri>{}));
    std::vector<Tri> open = sphere.triangles;
    open.pop_back();
    CHECK_FALSE(is_closed_surface(open));
    CHECK_THROWS_AS(point_sides(std::vector<Vec3>{Vec3::Zero()}, sphere.x, open), std::invalid_argument);
    // Two spheres sharing nothing are closed; a sheet is not.
    HandkerchiefOptions o;
    o.n = 3;
    CHECK_FALSE(is_closed_surface(generate_handkerchief(o).triangles));
}

TEST_CASE("point_in_surface: random points against a uv sphere agree with the winding number")
{
    const Vec3 centre(0.1, -0.2, 0.05);
    const Mesh sphere = generate_uv_sphere(0.3, 9, 12, centre);
    Random random(7);
    std::vector<Vec3> points;
    for (int k = 0; k < 2000; ++k) points.push_back(centre + random.vec3(-0.4, 0.4));
    const std::vector<PointSide> sides = point_sides(points, sphere.x, sphere.triangles);
    int inside = 0, checked = 0;
    for (std::size_t k = 0; k < points.size(); ++k) {
        CAPTURE(k);
        CAPTURE(test::show(points[k]));
        const double w = std::abs(winding_number(points[k], sphere.x, sphere.triangles));
        CHECK(sides[k] == point_side_brute_force(points[k], sphere.x, sphere.triangles));
        if (std::abs(w - 0.5) < 0.45) continue;  // close to the surface: the oracle is not trusted there
        ++checked;
        CHECK(sides[k] == (w > 0.5 ? PointSide::INSIDE : PointSide::OUTSIDE));
        inside += sides[k] == PointSide::INSIDE;
    }
    CHECK(checked > 1900);
    CHECK(inside > 400);  // a ball of radius 0.3 fills about 0.21 of the 0.8 m cube
}

TEST_CASE("point_in_surface: rays through vertices and edges are retried, points on the surface found")
{
    const Mesh sphere = generate_uv_sphere(0.3, 8, 10, Vec3::Zero());
    std::vector<Vec3> points;
    // From just inside, the +x ray runs exactly through a vertex of the sphere.
    for (const Vec3& v : sphere.x)
        if (v.x() > 0.2) points.push_back(v - Vec3(0.15, 0, 0));
    REQUIRE(points.size() > 3);
    for (PointSide s : point_sides(points, sphere.x, sphere.triangles)) CHECK(s == PointSide::INSIDE);
    // The vertices themselves lie on the surface.
    for (PointSide s : point_sides(sphere.x, sphere.x, sphere.triangles)) CHECK(s == PointSide::ON_SURFACE);

    // The cube's centre: the +x ray meets the face x = 1 on its diagonal;
    // (0.5, 0.25, 0.25) meets x = 1 on the diagonal y = z too.
    const Mesh cube = unit_cube();
    const std::vector<Vec3> cube_points{{0.5, 0.5, 0.5}, {0.5, 0.25, 0.25}, {0.5, 0.25, 0.75},
                                        {1.0, 0.5, 0.5}, {0.0, 0.0, 0.0},   {0.5, 1.0, 0.3},
                                        {1.5, 0.5, 0.5}, {0.5, 0.5, 1.0 + 1e-12}};
    const std::vector<PointSide> expected{PointSide::INSIDE,     PointSide::INSIDE,     PointSide::INSIDE,
                                          PointSide::ON_SURFACE, PointSide::ON_SURFACE, PointSide::ON_SURFACE,
                                          PointSide::OUTSIDE,    PointSide::OUTSIDE};
    const std::vector<PointSide> sides = point_sides(cube_points, cube.x, cube.triangles);
    for (std::size_t k = 0; k < cube_points.size(); ++k) {
        CAPTURE(k);
        CHECK(sides[k] == expected[k]);
        CHECK(point_side_brute_force(cube_points[k], cube.x, cube.triangles) == expected[k]);
    }
}
