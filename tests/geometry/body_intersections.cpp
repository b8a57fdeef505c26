#include "geometry/body_intersections.hpp"

#include "geometry/generate.hpp"
#include "geometry/point_in_surface.hpp"
#include "geometry/triangle_intersection.hpp"
#include "tests/support.hpp"

#include <cmath>

using namespace finesse;

namespace {

/// A 0.5 m sheet in the x-y plane, centred on `centre`.
Mesh sheet_at(const Vec3& centre, int32_t n)
{
    HandkerchiefOptions o;
    o.n = n;
    o.size = 0.5;
    Mesh m = generate_handkerchief(o);
    Vec3 mean = Vec3::Zero();
    for (const Vec3& p : m.x) mean += p;
    mean /= m.vertex_count();
    for (Vec3& p : m.x) p += centre - mean;
    return m;
}

TriangleSoup soup(const Mesh& m) { return {m.x, m.triangles}; }

std::vector<IndexPair> brute_force_pairs(const Mesh& a, const Mesh& b)
{
    std::vector<IndexPair> out;
    for (int32_t i = 0; i < a.triangle_count(); ++i)
        for (int32_t j = 0; j < b.triangle_count(); ++j) {
            const Tri &s = a.triangles[i], &t = b.triangles[j];
            if (triangles_meet(a.x[s[0]], a.x[s[1]], a.x[s[2]], b.x[t[0]], b.x[t[1]], b.x[t[2]])) out.emplace_back(i, j);
        }
    return out;
}

} // namespace

TEST_CASE("body_intersections: a sheet pushed through a sphere, against brute force")
{
    const Mesh sphere = generate_uv_sphere(0.2, 10, 14, Vec3::Zero());
    for (double z : {-0.3, -0.18, -0.05, 0.0, 0.13, 0.25}) {
        CAPTURE(z);
        const Mesh sheet = sheet_at(Vec3(0.01, -0.02, z), 12);
        const ClothBodyIntersections r = cloth_body_intersections(soup(sheet), soup(sphere));
        CHECK(r.body_closed);
        CHECK(r.intersecting_pairs == brute_force_pairs(sheet, sphere));
        std::vector<int32_t> inside;
        for (int32_t v = 0; v < sheet.vertex_count(); ++v)
            if (point_side_brute_force(sheet.x[v], sphere.x, sphere.triangles) != PointSide::OUTSIDE) inside.push_back(v);
        CHECK(r.inside_vertices == inside);
        CHECK((!r.intersecting_pairs.empty()) == (std::abs(z) < 0.2));
        if (std::abs(z) < 0.15) CHECK(!r.inside_vertices.empty());
        if (std::abs(z) > 0.2) CHECK(r.inside_vertices.empty());
    }
}

TEST_CASE("body_intersections: a cloth wholly inside has inside vertices and no pairs; an open body no inside test")
{
    const Mesh sphere = generate_uv_sphere(0.5, 10, 14, Vec3::Zero());
    const Mesh small = sheet_at(Vec3::Zero(), 4);  // 0.5 m across: its corners are 0.354 m from the centre
    const ClothBodyIntersections r = cloth_body_intersections(soup(small), soup(sphere));
    CHECK(r.intersecting_pairs.empty());
    CHECK(r.inside_vertices.size() == static_cast<std::size_t>(small.vertex_count()));

    Mesh open = sphere;
    open.triangles.pop_back();
    const ClothBodyIntersections o = cloth_body_intersections(soup(small), soup(open));
    CHECK_FALSE(o.body_closed);
    CHECK(o.inside_vertices.empty());
}

TEST_CASE("body_intersections: self-intersecting pairs of a tangle equal brute force by the mesh rule")
{
    for (TangleKind kind : {TangleKind::CLOSED, TangleKind::BBII, TangleKind::BLI}) {
        TangleOptions o;
        o.kind = kind;
        o.n = 8;
        const Mesh m = generate(o);
        std::vector<IndexPair> brute;
        for (int32_t i = 0; i < m.triangle_count(); ++i)
            for (int32_t j = i + 1; j < m.triangle_count(); ++j) {
                const Tri &a = m.triangles[i], &b = m.triangles[j];
                if (mesh_triangles_intersect(a, {m.x[a[0]], m.x[a[1]], m.x[a[2]]}, b, {m.x[b[0]], m.x[b[1]], m.x[b[2]]}))
                    brute.emplace_back(i, j);
            }
        CAPTURE(to_string(kind));
        CHECK(!brute.empty());
        CHECK(self_intersecting_triangle_pairs(soup(m)) == brute);
    }
    // A flat sheet does not intersect itself (its neighbours only touch).
    CHECK(self_intersecting_triangle_pairs(soup(sheet_at(Vec3::Zero(), 6))).empty());
}
