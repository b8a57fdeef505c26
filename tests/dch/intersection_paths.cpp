#include "dch/intersection_paths.hpp"

#include "dch/intersection_analysis.hpp"
#include "geometry/error.hpp"
#include "geometry/generate.hpp"
#include "geometry/obj_io.hpp"
#include "geometry/random.hpp"
#include "geometry/triangle_intersection.hpp"
#include "tests/dch/analysis_checks.hpp"
#include "tests/support.hpp"

#include <doctest/doctest.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <map>
#include <functional>
#include <numeric>

using namespace finesse;
using finesse::test::analyze;
using finesse::test::Analyzed;
using finesse::test::tangle;
using finesse::test::check_paths;

namespace {

std::multiset<IntersectionType> types(const IntersectionPaths& paths)
{
    std::multiset<IntersectionType> result;
    for (const Intersection& i : paths.intersections)
        result.insert(i.type);
    return result;
}

constexpr TangleKind ALL_KINDS[] = {TangleKind::CLOSED, TangleKind::CROSS, TangleKind::EIGHT, TangleKind::LL,
                                    TangleKind::BIBI,   TangleKind::BBII,  TangleKind::BLI};

IntersectionType expected_type(TangleKind kind) { return static_cast<IntersectionType>(static_cast<int>(kind)); }

Mesh exploded(int32_t n, uint64_t seed, double r0 = 0.125)
{
    ExplodedHandkerchiefOptions o;
    o.sheet.n = n;
    o.sheet.seed = seed;
    o.r0 = r0;
    return generate_exploded_handkerchief(o);
}

/// A triangle soup: `count` triangles with their own random vertices in the
/// unit cube, each about `size` across.
Mesh soup(int count, double size, uint64_t seed)
{
    Random random(seed);
    Mesh mesh;
    for (int t = 0; t < count; ++t) {
        const Vec3 centre(random.uniform(0, 1), random.uniform(0, 1), random.uniform(0, 1));
        const int32_t base = mesh.vertex_count();
        for (int k = 0; k < 3; ++k)
            mesh.x.push_back(centre + size * Vec3(random.uniform(-1, 1), random.uniform(-1, 1), random.uniform(-1, 1)));
        mesh.triangles.push_back({base, base + 1, base + 2});
    }
    set_planar_uv(mesh);
    return mesh;
}

/// The intersecting pairs by the exact closed-triangle rule of
/// triangle_intersection.hpp over every pair (for generic input the
/// perturbation changes nothing, so the two must agree).
std::vector<IndexPair> closed_rule_pairs(const Mesh& mesh)
{
    std::vector<IndexPair> pairs;
    for (int32_t i = 0; i < mesh.triangle_count(); ++i)
        for (int32_t j = i + 1; j < mesh.triangle_count(); ++j) {
            const auto& a = mesh.triangles[i];
            const auto& b = mesh.triangles[j];
            if (mesh_triangles_intersect(a, {mesh.x[a[0]], mesh.x[a[1]], mesh.x[a[2]]}, b,
                                         {mesh.x[b[0]], mesh.x[b[1]], mesh.x[b[2]]}))
                pairs.emplace_back(i, j);
        }
    return pairs;
}

} // namespace

TEST_SUITE("dch/intersection_paths")
{
    TEST_CASE("each tangle generator gives one intersection of its type at every resolution")
    {
        for (const TangleKind kind : ALL_KINDS)
            for (const int32_t n : {8, 16, 32}) {
                CAPTURE(to_string(kind));
                CAPTURE(n);
                const Analyzed a = analyze(tangle(kind, n));
                const IntersectionPaths& paths = a.analysis.paths;
                REQUIRE(paths.intersections.size() == 1);
                CHECK(paths.intersections[0].type == expected_type(kind));
                // CROSS is two paths through one loop vertex; every other
                // type here is one path.
                CHECK(paths.paths.size() == (kind == TangleKind::CROSS ? 2u : 1u));
                check_paths(a.mesh, a.topology, paths);
                const IntersectionPath& path = paths.paths[0];
                switch (kind) {
                case TangleKind::CLOSED:
                    CHECK(path.closed);
                    CHECK(paths.intersections[0].loop_vertices.empty());
                    break;
                case TangleKind::EIGHT: // both ends at one loop vertex
                    REQUIRE(!path.closed);
                    CHECK(path.nodes.front().kind == PathNode::Kind::LOOP_VERTEX);
                    CHECK(path.nodes.front().id == path.nodes.back().id);
                    CHECK(paths.intersections[0].loop_vertices.size() == 1);
                    break;
                case TangleKind::LL:
                    CHECK(paths.intersections[0].loop_vertices.size() == 2);
                    break;
                case TangleKind::CROSS: // two lenses; three loop vertices, the centre shared
                    CHECK(paths.intersections[0].loop_vertices.size() == 3);
                    CHECK(std::binary_search(paths.intersections[0].loop_vertices.begin(),
                                             paths.intersections[0].loop_vertices.end(), (n / 2) * (n + 1) + n / 2));
                    break;
                case TangleKind::BLI:
                    CHECK(paths.intersections[0].loop_vertices.size() == 1);
                    break;
                default: // BIBI, BBII: two boundary ends
                    CHECK(paths.intersections[0].loop_vertices.empty());
                    CHECK(!path.closed);
                }
            }
    }

    TEST_CASE("BBII and BIBI differ only in which sides the boundary edges are on")
    {
        // BBII: both boundary edges belong to sheet b; BIBI: one to each.
        const int32_t second = 17 * 17;
        for (const TangleKind kind : {TangleKind::BBII, TangleKind::BIBI}) {
            CAPTURE(to_string(kind));
            const Analyzed a = analyze(tangle(kind, 16));
            const IntersectionPath& path = a.analysis.paths.paths.at(0);
            const auto sheet_of_edge = [&](const PathNode& node) {
                return a.topology.edges[a.analysis.paths.points[node.id].edge][0] >= second;
            };
            const bool same = sheet_of_edge(path.nodes.front()) == sheet_of_edge(path.nodes.back());
            CHECK(same == (kind == TangleKind::BBII));
        }
    }

    TEST_CASE("the pair set equals brute force and the exact closed-triangle rule on generic input")
    {
        std::vector<std::pair<std::string, Mesh>> meshes;
        for (uint64_t seed = 1; seed <= 4; ++seed)
            meshes.emplace_back("exploded " + std::to_string(seed), exploded(10, seed));
        meshes.emplace_back("exploded, all vertices", [] {
            ExplodedHandkerchiefOptions o;
            o.sheet.n = 8;
            o.all = true;
            return generate_exploded_handkerchief(o);
        }());
        for (uint64_t seed = 1; seed <= 3; ++seed)
            meshes.emplace_back("soup " + std::to_string(seed), soup(300, 0.08, seed));
        for (const TangleKind kind : ALL_KINDS)
            meshes.emplace_back(std::string("tangle ") + to_string(kind), tangle(kind, 8));
        int64_t total = 0;
        for (const auto& [name, mesh] : meshes) {
            CAPTURE(name);
            const Analyzed a = analyze(mesh);
            const PairIntersections brute = intersect_all_triangle_pairs(a.mesh, a.topology);
            CHECK(a.analysis.paths.pairs == brute.pairs);
            CHECK(a.analysis.paths.pairs == closed_rule_pairs(a.mesh));
            check_paths(a.mesh, a.topology, a.analysis.paths);
            total += static_cast<int64_t>(brute.pairs.size());
        }
        MESSAGE(total << " intersecting pairs over " << meshes.size() << " meshes");
        CHECK(total > 1000); // the scenes do tangle
    }

    TEST_CASE("invariant under exact rotations, axis swaps, mirror images and relabelling")
    {
        std::vector<Mesh> meshes{exploded(10, 7), tangle(TangleKind::CROSS, 16), tangle(TangleKind::BBII, 16),
                                 tangle(TangleKind::EIGHT, 16)};
        Random random(99);
        for (std::size_t m = 0; m < meshes.size(); ++m) {
            CAPTURE(m);
            const Analyzed base = analyze(meshes[m]);
            const auto red_count = std::count(base.analysis.coloring.red_vertices.begin(),
                                              base.analysis.coloring.red_vertices.end(), 1);

            // Exact maps of the coordinates: a quarter turn about z, a cyclic
            // swap of the axes, a mirror image (it flips every orientation,
            // consistently).
            const std::vector<std::function<Vec3(const Vec3&)>> maps{
                [](const Vec3& p) { return Vec3(-p.y(), p.x(), p.z()); },
                [](const Vec3& p) { return Vec3(p.z(), p.x(), p.y()); },
                [](const Vec3& p) { return Vec3(-p.x(), p.y(), p.z()); }};
            for (std::size_t k = 0; k < maps.size(); ++k) {
                CAPTURE(k);
                Mesh moved = meshes[m];
                for (Vec3& p : moved.x)
                    p = maps[k](p);
                const Analyzed a = analyze(moved);
                CHECK(a.analysis.paths.pairs == base.analysis.paths.pairs);
                CHECK(types(a.analysis.paths) == types(base.analysis.paths));
                CHECK(a.analysis.coloring.red_vertices == base.analysis.coloring.red_vertices);
            }

            // A general rotation and translation (rounded: the input is
            // generic, so no decision is near enough to zero to change).
            {
                Mesh moved = meshes[m];
                const Eigen::Matrix3d r =
                    Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
                for (Vec3& p : moved.x)
                    p = r * p + Vec3(0.31, -1.7, 2.5);
                const Analyzed a = analyze(moved);
                CHECK(a.analysis.paths.pairs == base.analysis.paths.pairs);
                CHECK(types(a.analysis.paths) == types(base.analysis.paths));
                CHECK(a.analysis.coloring.red_vertices == base.analysis.coloring.red_vertices);
            }

            // Relabelled vertices and triangles: the same pairs and colors
            // through the relabelling.
            {
                const Mesh& original = meshes[m];
                std::vector<int32_t> vertex_of(original.x.size()), triangle_of(original.triangles.size());
                std::iota(vertex_of.begin(), vertex_of.end(), 0);
                std::iota(triangle_of.begin(), triangle_of.end(), 0);
                for (std::size_t i = vertex_of.size(); i > 1; --i)
                    std::swap(vertex_of[i - 1], vertex_of[static_cast<std::size_t>(random.next() % i)]);
                for (std::size_t i = triangle_of.size(); i > 1; --i)
                    std::swap(triangle_of[i - 1], triangle_of[static_cast<std::size_t>(random.next() % i)]);
                Mesh relabelled = original;
                for (std::size_t v = 0; v < original.x.size(); ++v)
                    relabelled.x[vertex_of[v]] = original.x[v];
                for (std::size_t t = 0; t < original.triangles.size(); ++t) {
                    const auto& tri = original.triangles[t];
                    relabelled.triangles[triangle_of[t]] = {vertex_of[tri[0]], vertex_of[tri[1]], vertex_of[tri[2]]};
                    relabelled.uv_triangles[triangle_of[t]] = original.uv_triangles[t];
                    relabelled.triangle_group[triangle_of[t]] = original.triangle_group[t];
                }
                const Analyzed a = analyze(relabelled);
                std::vector<IndexPair> mapped;
                for (const auto& [i, j] : base.analysis.paths.pairs)
                    mapped.push_back(std::minmax(triangle_of[i], triangle_of[j]));
                std::sort(mapped.begin(), mapped.end());
                CHECK(a.analysis.paths.pairs == mapped);
                CHECK(types(a.analysis.paths) == types(base.analysis.paths));
                int64_t agree = 0;
                for (std::size_t v = 0; v < original.x.size(); ++v)
                    agree += a.analysis.coloring.red_vertices[vertex_of[v]] == base.analysis.coloring.red_vertices[v];
                CHECK(agree == static_cast<int64_t>(original.x.size()));
            }
            MESSAGE("mesh " << m << ": " << base.analysis.paths.pairs.size() << " pairs, " << red_count << " red");
        }
    }

    TEST_CASE("degenerate contacts give consistent and unbroken paths")
    {
        // Flat sheets in one plane and sheets meeting exactly along edges and
        // at vertices: every test sees exact zeros, which the perturbation
        // decides. Whatever it decides, the paths must close up, and the
        // pair set must be the brute-force one.
        HandkerchiefOptions sheet;
        sheet.n = 6;
        sheet.size = 0.6; // cell 0.1
        std::vector<std::pair<std::string, Mesh>> cases;
        const auto two = [&](auto place) {
            TwoHandkerchiefsOptions o;
            o.sheet = sheet;
            o.gap = 0.0;
            Mesh mesh = generate_two_handkerchiefs(o);
            for (int32_t v = 49; v < mesh.vertex_count(); ++v)
                mesh.x[v] = place(mesh.x[v]);
            return mesh;
        };
        cases.emplace_back("coplanar, offset by half a cell", two([](const Vec3& p) -> Vec3 { return p + Vec3(0.05, 0.05, 0); }));
        cases.emplace_back("coplanar, vertices on vertices", two([](const Vec3& p) -> Vec3 { return p + Vec3(0.1, 0.2, 0); }));
        cases.emplace_back("coplanar, the same sheet twice", two([](const Vec3& p) -> Vec3 { return p; }));
        cases.emplace_back("coplanar, turned 45 degrees about a shared vertex", two([](const Vec3& p) -> Vec3 {
            const double c = std::sqrt(0.5);
            return Vec3(c * (p.x() - p.y()), c * (p.x() + p.y()), 0.0);
        }));
        cases.emplace_back("upright sheet standing on a grid line", two([](const Vec3& p) -> Vec3 {
            return Vec3(p.x(), 0.0, p.y() + 0.3); // the x-z plane, bottom edge on y = 0, z = 0
        }));
        cases.emplace_back("upright sheet through a grid line", two([](const Vec3& p) -> Vec3 {
            return Vec3(p.x(), 0.0, p.y()); // its middle row lies in the first sheet
        }));
        cases.emplace_back("tilted sheet whose middle column lies in the first", two([](const Vec3& p) -> Vec3 {
            return Vec3(p.x(), p.y(), 0.5 * p.x());
        }));
        cases.emplace_back("vertices exactly on triangles", two([](const Vec3& p) -> Vec3 {
            // Every other vertex of the second sheet lies in the first.
            return Vec3(p.x() + 0.03, p.y() + 0.07, std::fmod(std::round(p.x() * 10 + p.y() * 10) + 100, 2.0) * 0.02);
        }));
        Mesh folded = generate_handkerchief(sheet); // folded flat: the right half on the left
        for (Vec3& p : folded.x)
            if (p.x() > 0)
                p = Vec3(-p.x(), p.y(), 0.0);
        cases.emplace_back("folded flat onto itself", folded);
        for (const auto& [name, mesh] : cases) {
            CAPTURE(name);
            const Analyzed a = analyze(mesh);
            check_paths(a.mesh, a.topology, a.analysis.paths);
            CHECK(a.analysis.paths.pairs == intersect_all_triangle_pairs(a.mesh, a.topology).pairs);
            // A pair the perturbation keeps does touch in the exact input.
            for (const auto& [i, j] : a.analysis.paths.pairs) {
                const auto& p = a.mesh.triangles[i];
                const auto& q = a.mesh.triangles[j];
                CHECK(triangles_meet(a.mesh.x[p[0]], a.mesh.x[p[1]], a.mesh.x[p[2]], a.mesh.x[q[0]], a.mesh.x[q[1]],
                                     a.mesh.x[q[2]]));
            }
            MESSAGE(name << ": " << a.analysis.paths.pairs.size() << " pairs, " << a.analysis.paths.paths.size()
                         << " paths");
        }
    }

    TEST_CASE("the same result with 1 and 2 threads")
    {
        const Mesh mesh = exploded(20, 3);
        const Topology topology = Topology::build(mesh);
        IntersectionAnalysis one, two;
        {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
            one = analyze_intersections(mesh, topology);
        }
        {
            tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
            two = analyze_intersections(mesh, topology);
        }
        CHECK(one.paths.pairs == two.paths.pairs);
        CHECK(one.paths.points == two.paths.points);
        REQUIRE(one.paths.paths.size() == two.paths.paths.size());
        for (std::size_t p = 0; p < one.paths.paths.size(); ++p) {
            CHECK(one.paths.paths[p].segments == two.paths.paths[p].segments);
            CHECK(one.paths.paths[p].side_a == two.paths.paths[p].side_a);
            CHECK(one.paths.paths[p].type == two.paths.paths[p].type);
        }
        CHECK(one.coloring.red_vertices == two.coloring.red_vertices);
        CHECK(one.coloring.red_star_triangles == two.coloring.red_star_triangles);
        CHECK(one.paths.pairs.size() > 100);
    }

    TEST_CASE("a clean mesh has no pairs and no paths; a non-manifold mesh is refused")
    {
        const Analyzed clean = analyze(generate_handkerchief());
        CHECK(clean.analysis.paths.pairs.empty());
        CHECK(clean.analysis.paths.paths.empty());
        CHECK(std::count(clean.analysis.coloring.red_vertices.begin(), clean.analysis.coloring.red_vertices.end(), 1) ==
              0);

        Mesh fin = generate_handkerchief(HandkerchiefOptions{.n = 2});
        // A third triangle on the edge (0, 4): a fin.
        fin.x.emplace_back(0.0, 0.0, 1.0);
        fin.triangles.push_back({0, 4, fin.vertex_count() - 1});
        set_planar_uv(fin);
        const Topology topology = Topology::build(fin);
        CHECK_THROWS_WITH_AS(analyze_intersections(fin, topology),
                             doctest::Contains("edge (0, 4) has more than two triangles"), Error);
    }

    TEST_CASE("the seven seed meshes subdivided are classified as their names say" * doctest::test_suite("external"))
    {
        FINESSE_REQUIRE_SHARED_DATA(data);
        const std::map<std::string, IntersectionType> seeds{
            {"unit_Closed.obj", IntersectionType::CLOSED}, {"unit_Cross.obj", IntersectionType::CROSS},
            {"unit_Eight.obj", IntersectionType::EIGHT},   {"unit_LL.obj", IntersectionType::LL},
            {"unit_BIBI.obj", IntersectionType::BIBI},     {"unit_BBII.obj", IntersectionType::BBII},
            {"unit_BLI.obj", IntersectionType::BLI}};
        for (const auto& [file, type] : seeds) {
            const Mesh seed = read_obj(data / "untangling26-units" / file);
            for (int levels = 0; levels <= 3; ++levels) {
                CAPTURE(file);
                CAPTURE(levels);
                const Analyzed a = analyze(subdivide_midpoint(seed, levels));
                REQUIRE(a.analysis.paths.intersections.size() == 1);
                CHECK(a.analysis.paths.intersections[0].type == type);
                check_paths(a.mesh, a.topology, a.analysis.paths);
                CHECK(a.analysis.paths.pairs == intersect_all_triangle_pairs(a.mesh, a.topology).pairs);
            }
        }
    }
}
