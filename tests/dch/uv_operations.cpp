#include "dch/uv_operations.hpp"

#include "geometry/generate.hpp"

#include <doctest/doctest.h>

using namespace finesse;

namespace {

std::vector<std::vector<int32_t>> uv_vertex_triangles(const Mesh& mesh)
{
    std::vector<std::vector<int32_t>> result(mesh.uv_original.size());
    for (int32_t t = 0; t < mesh.triangle_count(); ++t)
        for (const int32_t u : mesh.uv_triangles[t])
            result[u].push_back(t);
    return result;
}

/// A fan around uv vertex 0 at the origin with the given rim, one panel,
/// world = uv (z = 0), wound counter-clockwise (or clockwise if `mirror`).
Mesh fan(const std::vector<Vec2>& rim, bool mirror = false)
{
    Mesh mesh;
    mesh.uv_original.push_back(Vec2::Zero());
    for (const Vec2& p : rim)
        mesh.uv_original.push_back(mirror ? Vec2(-p.x(), p.y()) : p);
    const auto n = static_cast<int32_t>(rim.size());
    for (int32_t i = 0; i < n; ++i) {
        const int32_t a = 1 + i, b = 1 + (i + 1) % n;
        mesh.triangles.push_back(mirror ? Tri{0, b, a} : Tri{0, a, b});
    }
    mesh.uv_triangles = mesh.triangles;
    mesh.uv_current = mesh.uv_original;
    for (const Vec2& p : mesh.uv_original)
        mesh.x.emplace_back(p.x(), p.y(), 0.0);
    mesh.has_design_uv = true;
    return mesh;
}

} // namespace

TEST_SUITE("dch/uv_operations")
{
    TEST_CASE("an operation moves its subject on the segment to the target's design uv")
    {
        const Mesh mesh = fan({{1, 0}, {0, 1}, {-1, 0}, {0, -1}});
        CHECK(operation_uv(mesh, 0, 1, 1.0) == mesh.uv_original[0]); // home, exactly
        const Vec2 half = operation_uv(mesh, 0, 1, 0.5);
        CHECK(half.x() == doctest::Approx(0.5));
        CHECK(half.y() == doctest::Approx(0.0));
        // The distance to the target scales with the scale.
        for (const double s : {0.8, 0.64, 0.1}) {
            CAPTURE(s);
            const Vec2 p = operation_uv(mesh, 0, 2, s);
            CHECK((p - mesh.uv_original[2]).norm() == doctest::Approx(s * 1.0));
        }
    }

    TEST_CASE("TIT: every target of a convex fan passes")
    {
        for (const bool mirror : {false, true}) {
            CAPTURE(mirror);
            const Mesh mesh = fan({{1, 0}, {0.7, 0.7}, {0, 1}, {-1, 0}, {-0.2, -1}, {0.6, -0.8}}, mirror);
            const auto triangles = uv_vertex_triangles(mesh);
            for (int32_t target = 1; target <= 6; ++target) {
                CAPTURE(target);
                const int32_t subject[] = {0};
                CHECK(passes_tit(mesh, triangles, subject, target));
            }
        }
    }

    TEST_CASE("TIT: a concave fan rejects the target that would invert a triangle (thesis Figure 4.4)")
    {
        // Rim vertex 2 is a deep notch next to the centre: the fan is star-
        // shaped, and only targets in its kernel (the notch itself, and the
        // far corner 5) keep every triangle upright when the centre lands on
        // them; the others fold a triangle at the notch.
        for (const bool mirror : {false, true}) {
            CAPTURE(mirror);
            const Mesh mesh = fan({{1, 0}, {0.05, 0.05}, {0, 1}, {-1, 0.2}, {-1, -1}, {0.5, -1}}, mirror);
            const auto triangles = uv_vertex_triangles(mesh);
            const auto passes = [&](int32_t target) {
                const int32_t subject[] = {0};
                return passes_tit(mesh, triangles, subject, target);
            };
            CHECK(passes(2));
            CHECK(passes(5));
            CHECK(!passes(1));
            CHECK(!passes(3));
            CHECK(!passes(4));
            CHECK(!passes(6));
        }
    }

    TEST_CASE("TIT of a shrinkage: two subjects moved onto the third vertex")
    {
        // A regular grid: shrinking a triangle's edge onto its third vertex
        // keeps every other triangle of the two fans positive.
        HandkerchiefOptions o;
        o.n = 4;
        const Mesh mesh = generate_handkerchief(o);
        const auto triangles = uv_vertex_triangles(mesh);
        // Triangle (6, 7, 12) of cell (1, 1): edge 6-7 onto 12.
        const int32_t subjects[] = {6, 7};
        CHECK(passes_tit(mesh, triangles, subjects, 12));
        // Onto a vertex far outside both fans, triangles flip.
        const int32_t far_subjects[] = {6, 7};
        CHECK(!passes_tit(mesh, triangles, far_subjects, 24));
    }
}
