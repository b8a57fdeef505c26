#include "dch/coloring.hpp"

#include "dch/intersection_analysis.hpp"
#include "geometry/generate.hpp"
#include "tests/dch/analysis_checks.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <set>

using namespace finesse;
using finesse::test::analyze;
using finesse::test::Analyzed;
using finesse::test::tangle;

namespace {


int64_t count_red(const Coloring& c) { return std::count(c.red_vertices.begin(), c.red_vertices.end(), 1); }

/// Checks the color of every vertex the predicate is sure about: `red(v)`
/// returns 1 for surely red, 0 for surely green, -1 for near the path (not
/// checked). Returns how many were checked red.
int64_t check_sides(const Analyzed& a, const std::function<int(int32_t)>& red)
{
    int64_t checked_red = 0;
    for (int32_t v = 0; v < a.mesh.vertex_count(); ++v) {
        const int expected = red(v);
        if (expected < 0)
            continue;
        CAPTURE(v);
        CHECK(a.analysis.coloring.red_vertices[v] == expected);
        checked_red += expected;
    }
    return checked_red;
}

} // namespace

TEST_SUITE("dch/coloring")
{
    // Sheet coordinates: n = 32 cells over 0.5 m (cell 1/64 m); the folded
    // tangles keep a vertex's (u, v) = its grid position, the second sheet
    // of the two-sheet tangles starts at id 33 * 33.
    constexpr int32_t N = 32;
    constexpr double SIDE = 0.5, CELL = SIDE / N;
    const auto grid_uv = [](int32_t v) {
        const int32_t local = v % ((N + 1) * (N + 1));
        return Vec2((local % (N + 1)) * CELL - 0.5 * SIDE, (local / (N + 1)) * CELL - 0.5 * SIDE);
    };
    const auto on_second_sheet = [](int32_t v) { return v >= (N + 1) * (N + 1); };

    TEST_CASE("CLOSED: both discs inside the circle are red on both sheets")
    {
        const Analyzed a = analyze(tangle(TangleKind::CLOSED, N));
        // The bump crosses the flat sheet on a circle of radius ~0.176 side
        // about the origin.
        const int64_t red = check_sides(a, [&](int32_t v) {
            const double r = a.mesh.x[v].head<2>().norm() / SIDE;
            return r < 0.14 ? 1 : (r > 0.21 ? 0 : -1);
        });
        CHECK(red > 40);
        bool red_on[2] = {false, false};
        for (int32_t v = 0; v < a.mesh.vertex_count(); ++v)
            red_on[on_second_sheet(v)] |= a.analysis.coloring.red_vertices[v] != 0;
        CHECK((red_on[0] && red_on[1]));
        // Two red pieces, one disc on each sheet; green vertices have none.
        const Coloring& c = a.analysis.coloring;
        std::set<int32_t> pieces[2];
        for (int32_t v = 0; v < a.mesh.vertex_count(); ++v) {
            CHECK((c.red_piece[v] >= 0) == (c.red_vertices[v] != 0));
            if (c.red_piece[v] >= 0)
                pieces[on_second_sheet(v)].insert(c.red_piece[v]);
        }
        CHECK(pieces[0].size() == 1);
        CHECK(pieces[1].size() == 1);
        CHECK(*pieces[0].begin() != *pieces[1].begin());
    }

    TEST_CASE("BBII: the end of the strip under the sheet is red and the sheet is green")
    {
        const Analyzed a = analyze(tangle(TangleKind::BBII, N));
        const double cut = 0.27 * SIDE; // the strip passes z = 0 at x = 0.27 side
        const int64_t red = check_sides(a, [&](int32_t v) {
            if (!on_second_sheet(v))
                return 0;
            const double x = a.mesh.x[v].x();
            return x > cut + 1.5 * CELL ? 1 : (x < cut - 1.5 * CELL ? 0 : -1);
        });
        CHECK(red > 50);
    }

    TEST_CASE("BIBI and BLI make no vertex red; BIBI gives red* triangles at its interior ends")
    {
        for (const TangleKind kind : {TangleKind::BIBI, TangleKind::BLI})
            for (const int32_t n : {8, 16, 32}) {
                CAPTURE(to_string(kind));
                CAPTURE(n);
                const Analyzed a = analyze(tangle(kind, n));
                CHECK(count_red(a.analysis.coloring) == 0);
                CHECK(a.analysis.coloring.out_most_red_vertices.empty());
                CHECK(!a.analysis.paths.pairs.empty());
                if (kind == TangleKind::BIBI) {
                    // One at each I end: the triangle the other sheet's
                    // boundary edge pierces, entered through one red edge.
                    CHECK(a.analysis.coloring.red_star_triangles.size() == 2);
                    for (const int32_t t : a.analysis.coloring.red_star_triangles) {
                        bool pierced_by_boundary = false;
                        for (const IntersectionPoint& p : a.analysis.paths.points)
                            pierced_by_boundary |= p.triangle == t && a.topology.edge_triangles[p.edge].size() == 1;
                        CHECK(pierced_by_boundary);
                    }
                }
            }
    }

    TEST_CASE("LL EIGHT and CROSS: the lenses between the fold's layers are red")
    {
        // Top half (u > 0) at world x = -0.79 u, over the bottom half; the
        // lens of the top half lies under the bottom one. Bottom-half
        // vertices under a lens point are red too (the mirror preimage).
        struct Case {
            TangleKind kind;
            std::function<double(double)> lens; ///< lens width in u at v (<= 0: none)
        };
        const double a_ll = 0.2 * SIDE, b_ll = 0.27 * SIDE;
        const double a_cross = 0.2 * SIDE, b_cross = 0.22 * SIDE;
        const Case cases[] = {
            {TangleKind::LL, [&](double v) { return a_ll * (1 - v * v / (b_ll * b_ll)); }},
            {TangleKind::CROSS,
             [&](double v) {
                 const double t = (std::abs(v) - b_cross) / b_cross;
                 return a_cross * (1 - t * t);
             }},
            {TangleKind::EIGHT, [&](double v) {
                 // |v| < 0.9 u (1 - u / U): solve for the u range at this v.
                 const double reach = 0.41 * SIDE, m = 0.9;
                 return std::abs(v) < m * reach / 4 ? reach : 0.0; // coarse: checked below by the curve itself
             }}};
        for (const Case& c : cases) {
            CAPTURE(to_string(c.kind));
            const Analyzed a = analyze(tangle(c.kind, N));
            const auto inside = [&](double u, double v) -> int {
                // Distance-to-curve margin of 1.5 cells either way.
                if (c.kind == TangleKind::EIGHT) {
                    const double reach = 0.41 * SIDE, m = 0.9;
                    const double f = std::abs(v) - m * u * (1 - u / reach); // < 0 inside
                    return f < -1.5 * CELL ? 1 : (f > 1.5 * CELL ? 0 : -1);
                }
                const double width = c.lens(v);
                if (width <= 0)
                    return u > 1.5 * CELL ? 0 : -1;
                return u < width - 1.5 * CELL && u > 1.5 * CELL ? 1 : (u > width + 1.5 * CELL ? 0 : -1);
            };
            const int64_t red = check_sides(a, [&](int32_t v) {
                const Vec2 uv = grid_uv(v);
                // Top half: its own (u, v); bottom half at world x = -0.79 u.
                const double u = uv.x() > 0 ? uv.x() : -uv.x() / 0.79;
                return inside(u, uv.y());
            });
            CHECK(red > 5);
        }
    }

    TEST_CASE("the bounded flood fills give the coloring the unbounded ones give")
    {
        std::vector<Mesh> meshes;
        for (uint64_t seed = 1; seed <= 6; ++seed) {
            ExplodedHandkerchiefOptions o;
            o.sheet.n = 14;
            o.sheet.seed = seed;
            meshes.push_back(generate_exploded_handkerchief(o));
        }
        for (const TangleKind kind : {TangleKind::CLOSED, TangleKind::CROSS, TangleKind::EIGHT, TangleKind::LL,
                                      TangleKind::BIBI, TangleKind::BBII, TangleKind::BLI})
            meshes.push_back(tangle(kind, 16));
        int64_t red = 0, intersections = 0;
        for (std::size_t m = 0; m < meshes.size(); ++m) {
            CAPTURE(m);
            const Analyzed a = analyze(meshes[m]);
            CHECK(a.analysis.coloring.red_vertices == test::unbounded_red_vertices(a.mesh, a.topology, a.analysis.paths));
            test::check_coloring_definitions(a.mesh, a.topology, a.analysis.paths, a.analysis.coloring);
            red += count_red(a.analysis.coloring);
            intersections += static_cast<int64_t>(a.analysis.paths.intersections.size());
        }
        MESSAGE(red << " red vertices from " << intersections << " intersections");
        CHECK(intersections > 20);
    }

    TEST_CASE("a small tangle in a big sheet: the flood fill walks about the small side only")
    {
        const Analyzed a = analyze(tangle(TangleKind::CLOSED, 96));
        const int64_t red = count_red(a.analysis.coloring);
        // A full fill would visit every one of the 2 x 97^2 vertices; the
        // interleaved fills stop when the outside has outgrown both discs.
        MESSAGE(a.analysis.coloring.flood_fill_visits << " visits, " << red << " red, " << a.mesh.vertex_count()
                                                      << " vertices");
        CHECK(red > 0);
        CHECK(a.analysis.coloring.flood_fill_visits < 4 * red);
        CHECK(a.analysis.coloring.flood_fill_visits < a.mesh.vertex_count() / 4);
    }

    TEST_CASE("ties between equal pieces go to the piece with the smallest vertex")
    {
        // Two identical sheets crossing symmetrically: the flat one cut by an
        // upright one through its middle column, whose own middle row lies
        // in the flat one. By symmetry of the cut, equal halves arise; the
        // result must match the unbounded rule, whatever it is.
        TwoHandkerchiefsOptions o;
        o.sheet.n = 8;
        o.sheet.size = 0.8;
        o.gap = 0.0;
        Mesh mesh = generate_two_handkerchiefs(o);
        for (int32_t v = 81; v < mesh.vertex_count(); ++v)
            mesh.x[v] = Vec3(0.013, mesh.x[v].x(), mesh.x[v].y() + 0.0071);
        const Analyzed a = analyze(mesh);
        CHECK(!a.analysis.paths.pairs.empty());
        CHECK(a.analysis.coloring.red_vertices == test::unbounded_red_vertices(a.mesh, a.topology, a.analysis.paths));
    }
}

TEST_SUITE("dch/coloring")
{
    /// A flat 6 x 6 sheet and its centre vertex c.
    struct CentreSheet {
        Mesh mesh;
        Topology topology;
        int32_t c = 3 * 7 + 3;
    };

    CentreSheet centre_sheet()
    {
        HandkerchiefOptions o;
        o.n = 6;
        CentreSheet sheet;
        sheet.mesh = generate_handkerchief(o);
        sheet.topology = Topology::build(sheet.mesh);
        return sheet;
    }

    /// Paths written by hand around the centre vertex c of a 6 x 6 sheet:
    /// path k crosses the edges at c for which `takes(k, edge index among
    /// c's edges)` holds, once each, and belongs to intersection
    /// `intersection_of(k)`.
    IntersectionPaths paths_around_centre(const Topology& topology, int32_t c, int32_t path_count,
                                          const std::function<bool(int32_t, int32_t)>& takes,
                                          const std::function<int32_t(int32_t)>& intersection_of)
    {
        IntersectionPaths paths;
        for (int32_t k = 0; k < path_count; ++k) {
            IntersectionPath path;
            int32_t at_c = 0;
            for (int32_t e = 0; e < topology.edge_count(); ++e) {
                if (topology.edges[e][0] != c && topology.edges[e][1] != c)
                    continue;
                if (takes(k, at_c++)) {
                    path.nodes.push_back({PathNode::Kind::CROSSING, static_cast<int32_t>(paths.points.size())});
                    IntersectionPoint point;
                    point.edge = e;
                    paths.points.push_back(point);
                }
            }
            path.closed = true;
            path.type = IntersectionType::CROSS;
            path.intersection = intersection_of(k);
            if (path.intersection >= static_cast<int32_t>(paths.intersections.size()))
                paths.intersections.resize(path.intersection + 1);
            paths.intersections[path.intersection].type = IntersectionType::CROSS;
            paths.intersections[path.intersection].paths.push_back(k);
            paths.paths.push_back(path);
        }
        return paths;
    }

    TEST_CASE("a vertex poked through both layers of a fold is red: an edge crossed twice is cut")
    {
        // The exploded handkerchief made this: one intersection of two paths
        // that both run around vertex c, one per layer. Each path crosses
        // every edge at c once; each edge is crossed twice, which a parity
        // would let cancel, leaving c green.
        const auto [mesh, topology, c] = centre_sheet();
        const IntersectionPaths paths = paths_around_centre(
            topology, c, 2, [](int32_t, int32_t) { return true; }, [](int32_t) { return 0; });
        const Coloring coloring = color_intersections(mesh, topology, paths);
        CHECK(count_red(coloring) == 1);
        CHECK(coloring.red_vertices[c] == 1);
        CHECK(coloring.red_vertices == test::unbounded_red_vertices(mesh, topology, paths));
    }

    TEST_CASE("a vertex that two intersections cut off together is red, however their paths are grouped")
    {
        // Two paths, each crossing half of the edges at c: neither alone
        // cuts c off, both together do. The coloring must not depend on
        // whether they form one intersection or two: a step that merges or
        // splits intersections without a crossing would recolor c.
        const auto [mesh, topology, c] = centre_sheet();
        const auto half = [](int32_t k, int32_t at_c) { return at_c % 2 == k; };
        const IntersectionPaths apart = paths_around_centre(topology, c, 2, half, [](int32_t k) { return k; });
        const IntersectionPaths together = paths_around_centre(topology, c, 2, half, [](int32_t) { return 0; });
        REQUIRE(apart.intersections.size() == 2);
        const Coloring coloring = color_intersections(mesh, topology, apart);
        CHECK(count_red(coloring) == 1);
        CHECK(coloring.red_vertices[c] == 1);
        CHECK(coloring.red_vertices == color_intersections(mesh, topology, together).red_vertices);
        CHECK(coloring.red_vertices == test::unbounded_red_vertices(mesh, topology, apart));
    }

    TEST_CASE("loop vertices are red, and a BLI's loop vertex is not")
    {
        for (const TangleKind kind : {TangleKind::LL, TangleKind::BLI}) {
            CAPTURE(to_string(kind));
            const Analyzed a = analyze(tangle(kind, 16));
            int64_t loops = 0;
            for (const Intersection& intersection : a.analysis.paths.intersections)
                for (const int32_t v : intersection.loop_vertices) {
                    ++loops;
                    CHECK(a.analysis.coloring.red_vertices[v] == (intersection.type != IntersectionType::BLI));
                    // Each loop vertex is a red piece of its own.
                    if (intersection.type != IntersectionType::BLI) {
                        const int32_t piece = a.analysis.coloring.red_piece[v];
                        CHECK(piece >= 0);
                        CHECK(std::count(a.analysis.coloring.red_piece.begin(), a.analysis.coloring.red_piece.end(),
                                         piece) == 1);
                    }
                }
            CHECK(loops > 0);
        }
    }
}

TEST_SUITE("dch/coloring")
{
    TEST_CASE("an LL's corridor: a chain of red vertices between its loop vertices, only through vertices red before")
    {
        for (const int32_t n : {8, 12, 16}) {
            CAPTURE(n);
            const Analyzed a = analyze(tangle(TangleKind::LL, n));
            const IntersectionPaths& paths = a.analysis.paths;
            const Coloring plain = a.analysis.coloring;
            CHECK(plain.corridor_vertices.empty()); // off unless asked for

            const Coloring with = color_intersections(a.mesh, a.topology, paths, {.ll_corridors = true, .was_red = {}});
            // The loop vertices of the paths that run between two of them.
            std::vector<std::array<int32_t, 2>> ends;
            for (const IntersectionPath& path : paths.paths)
                if (!path.closed && path.nodes.front().kind == PathNode::Kind::LOOP_VERTEX &&
                    path.nodes.back().kind == PathNode::Kind::LOOP_VERTEX &&
                    path.nodes.front().id != path.nodes.back().id)
                    ends.push_back({path.nodes.front().id, path.nodes.back().id});
            REQUIRE(!ends.empty());
            // Every corridor vertex is red, a piece of its own, and the
            // corridor joins each such pair of loop vertices by mesh edges.
            std::set<int32_t> chain(with.corridor_vertices.begin(), with.corridor_vertices.end());
            // The fold's loop vertices lie apart (2 to 6 corridor vertices).
            CHECK(!with.corridor_vertices.empty());
            for (const int32_t v : with.corridor_vertices) {
                CHECK(with.red_vertices[v] == 1);
                CHECK(std::count(with.red_piece.begin(), with.red_piece.end(), with.red_piece[v]) == 1);
            }
            for (const auto& [from, to] : ends) {
                std::set<int32_t> reached{from}, frontier{from};
                while (!frontier.empty() && !reached.count(to)) {
                    std::set<int32_t> next;
                    for (const EdgeKey& e : a.topology.edges)
                        for (int side = 0; side < 2; ++side)
                            if (frontier.count(e[side]) && !reached.count(e[1 - side]) &&
                                (chain.count(e[1 - side]) || e[1 - side] == to))
                                next.insert(e[1 - side]);
                    reached.insert(next.begin(), next.end());
                    frontier = std::move(next);
                }
                CAPTURE(from);
                CAPTURE(to);
                CHECK(reached.count(to) == 1);
            }
            // The corridor only adds red: everything red without it is red.
            for (int32_t v = 0; v < a.mesh.vertex_count(); ++v)
                if (plain.red_vertices[v]) CHECK(with.red_vertices[v] == 1);

            // With a coloring before in which nothing was red, no corridor:
            // the coloring is the plain one.
            const std::vector<uint8_t> none(a.mesh.x.size(), 0);
            const Coloring after_nothing =
                color_intersections(a.mesh, a.topology, paths, {.ll_corridors = true, .was_red = none});
            CHECK(after_nothing.corridor_vertices.empty());
            CHECK(after_nothing.red_vertices == plain.red_vertices);
            // After its own coloring, the same corridor.
            const Coloring again =
                color_intersections(a.mesh, a.topology, paths, {.ll_corridors = true, .was_red = with.red_vertices});
            CHECK(again.corridor_vertices == with.corridor_vertices);
            CHECK(again.red_vertices == with.red_vertices);
        }
    }
}
