#include "geometry/error.hpp"
#include "geometry/generate.hpp"
#include "geometry/obj_io.hpp"
#include "geometry/topology.hpp"
#include "geometry/validate.hpp"
#include "tests/support.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

using namespace finesse;

namespace {

/// Invariants every topology must satisfy, whatever the mesh.
void check_invariants(const Mesh& mesh, const Topology& topo)
{
    // Each triangle's three edges exist and list the triangle.
    for (int32_t t = 0; t < mesh.triangle_count(); ++t)
        for (int k = 0; k < 3; ++k) {
            const int32_t e = topo.triangle_edges[t][k];
            REQUIRE(e >= 0);
            CHECK(topo.edges[e] == edge_key(mesh.triangles[t][k], mesh.triangles[t][(k + 1) % 3]));
            const auto tris = topo.edge_triangles[e];
            CHECK(std::find(tris.begin(), tris.end(), t) != tris.end());
        }
    CHECK(std::is_sorted(topo.edges.begin(), topo.edges.end()));
    for (int32_t e = 0; e < topo.edge_count(); ++e) CHECK(topo.find_edge(topo.edges[e][1], topo.edges[e][0]) == e);
    // Against a search of the whole (sorted) list, for pairs of vertices
    // whose ids differ by at most 64 (every pair on a small mesh) and ids
    // out of range.
    for (int32_t a = -1; a <= mesh.vertex_count(); ++a)
        for (int32_t b = std::max(-1, a - 64); b <= std::min(mesh.vertex_count(), a + 64); ++b) {
            const auto it = std::lower_bound(topo.edges.begin(), topo.edges.end(), edge_key(a, b));
            const bool found = it != topo.edges.end() && *it == edge_key(a, b);
            const int32_t expected = found ? static_cast<int32_t>(it - topo.edges.begin()) : -1;
            if (topo.find_edge(a, b) != expected) FAIL_CHECK("find_edge(" << a << ", " << b << ")");
        }

    const bool manifold = topo.non_manifold_edges.empty();
    int64_t interior = 0;
    for (int32_t e = 0; e < topo.edge_count(); ++e) interior += topo.edge_triangles[e].size() == 2;
    CHECK(interior + static_cast<int64_t>(topo.boundary_edges.size() + topo.non_manifold_edges.size()) ==
          topo.edge_count());

    // Boundary loops use every boundary edge once and follow boundary edges.
    std::size_t loop_edges = 0;
    for (const auto& loop : topo.boundary_loops) {
        loop_edges += loop.size();
        // Closed where the boundary is manifold; an open chain at a pinch otherwise.
        for (std::size_t i = 0; i + (manifold ? 0 : 1) < loop.size(); ++i) {
            const int32_t e = topo.find_edge(loop[i], loop[(i + 1) % loop.size()]);
            REQUIRE(e >= 0);
            CHECK(topo.edge_triangles[e].size() == 1);
        }
    }
    if (manifold) CHECK(loop_edges == topo.boundary_edges.size());

    // Euler characteristic: chi = sum over components of 2 - 2g - b, g >= 0.
    if (manifold) {
        const int64_t twice_genus = 2 * topo.component_count() - static_cast<int64_t>(topo.boundary_loops.size()) -
                                    topo.euler_characteristic();
        CAPTURE(twice_genus);
        CHECK(twice_genus >= 0);
        CHECK(twice_genus % 2 == 0);
    }

    // uv vertices: owned by one world vertex, in one panel.
    for (int32_t t = 0; t < mesh.triangle_count(); ++t)
        for (int k = 0; k < 3; ++k) {
            const int32_t u = mesh.uv_triangles[t][k];
            CHECK(topo.uv_vertex_world[u] == mesh.triangles[t][k]);
            CHECK(topo.panel_of_uv_vertex[u] == topo.panel_of_triangle[t]);
        }

    // Seam pairing: each uv-boundary edge is a world boundary edge or one of
    // the two sides of a seam edge.
    std::map<EdgeKey, int> uv_edge_use;
    for (const Tri& t : mesh.uv_triangles)
        for (int k = 0; k < 3; ++k) ++uv_edge_use[edge_key(t[k], t[(k + 1) % 3])];
    int64_t uv_boundary = 0;
    for (const auto& [edge, count] : uv_edge_use) uv_boundary += count == 1;
    if (manifold)
        CHECK(uv_boundary == static_cast<int64_t>(topo.boundary_edges.size() + 2 * topo.seam_edges.size()));
    const std::set<int32_t> seam_vertex_set(topo.seam_vertices.begin(), topo.seam_vertices.end());
    // A seam edge has a seam vertex at one end at least (a dart's tip keeps one uv vertex).
    for (int32_t e : topo.seam_edges)
        CHECK(seam_vertex_set.count(topo.edges[e][0]) + seam_vertex_set.count(topo.edges[e][1]) >= 1);
    for (int32_t w : topo.seam_vertices) CHECK(topo.world_uv_vertices[w].size() >= 2);

    // Fans hold exactly the uv neighbours; interior uv vertices have closed fans.
    std::vector<std::set<int32_t>> neighbours(mesh.uv_vertex_count());
    for (const Tri& t : mesh.uv_triangles)
        for (int k = 0; k < 3; ++k) {
            neighbours[t[k]].insert(t[(k + 1) % 3]);
            neighbours[t[k]].insert(t[(k + 2) % 3]);
        }
    std::vector<uint8_t> on_uv_boundary(mesh.uv_vertex_count(), 0);
    for (const auto& [edge, count] : uv_edge_use)
        if (count == 1) on_uv_boundary[edge[0]] = on_uv_boundary[edge[1]] = 1;
    for (int32_t u = 0; u < mesh.uv_vertex_count(); ++u) {
        const auto fan = topo.uv_fans[u];
        const std::set<int32_t> fan_set(fan.begin(), fan.end());
        CAPTURE(u);
        CHECK(fan_set == neighbours[u]);
        if (manifold && topo.uv_fan_simple[u]) {
            CHECK(fan.size() == neighbours[u].size());
            CHECK(static_cast<bool>(topo.uv_fan_closed[u]) == !on_uv_boundary[u]);
        }
    }
}

} // namespace

TEST_CASE("handkerchief: a disk with one boundary loop and one panel")
{
    for (int n : {1, 2, 5, 14}) {
        CAPTURE(n);
        HandkerchiefOptions o;
        o.n = n;
        const Mesh mesh = generate_handkerchief(o);
        const Topology topo = Topology::build(mesh);
        check_invariants(mesh, topo);
        CHECK(topo.euler_characteristic() == 1);
        CHECK(topo.boundary_loops.size() == 1);
        CHECK(topo.boundary_loops[0].size() == static_cast<std::size_t>(4 * n));
        CHECK(topo.panel_count == 1);
        CHECK(topo.panel_labels[0] == "handkerchief");
        CHECK(topo.seam_vertices.empty());
        CHECK(topo.edge_count() == 3 * n * n + 2 * n);
        CHECK(validate(mesh).issues.empty());
    }
}

TEST_CASE("uv fans are ordered counter-clockwise")
{
    HandkerchiefOptions o;
    o.n = 2;
    const Mesh mesh = generate_handkerchief(o);
    const Topology topo = Topology::build(mesh);
    // The centre vertex 4 of a 2 x 2 grid: its closed fan, in uv, turns ccw.
    const auto fan = topo.uv_fans[4];
    REQUIRE(topo.uv_fan_closed[4]);
    REQUIRE(fan.size() == 6);
    CHECK(fan[0] == 0);  // starts at the smallest neighbour
    double turned = 0;
    for (std::size_t i = 0; i < fan.size(); ++i) {
        const Vec2 a = mesh.uv_original[fan[i]] - mesh.uv_original[4];
        const Vec2 b = mesh.uv_original[fan[(i + 1) % fan.size()]] - mesh.uv_original[4];
        const double cross = a.x() * b.y() - a.y() * b.x();
        CHECK(cross > 0);
        turned += std::atan2(cross, a.dot(b));
    }
    CHECK(turned == doctest::Approx(2 * M_PI));
    // A corner's open fan runs from one boundary neighbour to the other.
    const auto corner = topo.uv_fans[0];
    CHECK_FALSE(topo.uv_fan_closed[0]);
    CHECK(std::vector<int32_t>(corner.begin(), corner.end()) == std::vector<int32_t>{1, 4, 3});
}

TEST_CASE("two handkerchiefs: two panels, two components")
{
    const Mesh mesh = generate_two_handkerchiefs();
    const Topology topo = Topology::build(mesh);
    check_invariants(mesh, topo);
    CHECK(topo.panel_count == 2);
    CHECK(topo.component_count() == 2);
    CHECK(topo.boundary_loops.size() == 2);
    CHECK(topo.euler_characteristic() == 2);
    CHECK(topo.panel_labels == std::vector<std::string>{"sheet_a", "sheet_b"});
}

TEST_CASE("tube: a cylinder of two panels joined by two seams")
{
    TubeOptions o;
    o.columns = 6;
    o.rows = 4;
    const Mesh mesh = generate_tube(o);
    const Topology topo = Topology::build(mesh);
    check_invariants(mesh, topo);
    CHECK(topo.euler_characteristic() == 0);
    CHECK(topo.boundary_loops.size() == 2);
    CHECK(topo.component_count() == 1);
    CHECK(topo.panel_count == 2);
    CHECK(topo.panel_labels == std::vector<std::string>{"front", "back"});
    CHECK(topo.seam_vertices.size() == 2u * (o.rows + 1));
    CHECK(topo.seam_edges.size() == 2u * o.rows);
    CHECK(topo.darts.empty());
    CHECK(validate(mesh).issues.empty());
}

TEST_CASE("a dart: two uv vertices of one panel on one world vertex")
{
    // One panel with a wedge cut out of its bottom edge, closed in world
    // space: world vertex 1 carries uv 1 (left of the cut) and uv 2 (right),
    // and the world edge (1, 4) is the dart's seam.
    Mesh mesh;
    mesh.x = {{0, 0, 0}, {1, 0, 0.3}, {2, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 1, 0}};
    mesh.uv_original = {{0, 0}, {0.8, 0}, {1.2, 0}, {2, 0}, {0, 1}, {1, 1}, {2, 1}};
    mesh.uv_current = mesh.uv_original;
    mesh.has_design_uv = true;
    mesh.triangles = {{0, 1, 4}, {0, 4, 3}, {1, 2, 5}, {1, 5, 4}};
    mesh.uv_triangles = {{0, 1, 5}, {0, 5, 4}, {2, 3, 6}, {2, 6, 5}};
    const Topology topo = Topology::build(mesh);
    check_invariants(mesh, topo);
    CHECK(topo.panel_count == 1);
    REQUIRE(topo.darts.size() == 1);
    CHECK(topo.darts[0].vertex == 1);
    CHECK(topo.darts[0].panel == 0);
    CHECK(topo.darts[0].uv_vertices == std::vector<int32_t>{1, 2});
    CHECK(topo.seam_vertices == std::vector<int32_t>{1});
    REQUIRE(topo.seam_edges.size() == 1);
    CHECK(topo.edges[topo.seam_edges[0]] == EdgeKey{1, 4});
    CHECK(validate(mesh).issues.empty());  // both sides of the dart have the same uv length
}

TEST_CASE("creases become per-edge rest angles")
{
    HandkerchiefOptions o;
    o.n = 2;
    Mesh mesh = generate_handkerchief(o);
    mesh.creases.push_back({1, 4, 0.5});
    const Topology topo = Topology::build(mesh);
    CHECK(topo.edge_rest_angle[topo.find_edge(4, 1)] == 0.5);
    CHECK(topo.edge_rest_angle[topo.find_edge(0, 1)] == 0.0);
    mesh.creases.push_back({0, 8, 0.5});
    CHECK_THROWS_WITH_AS(Topology::build(mesh), "mesh: crease (0, 8) is not an edge of the mesh", Error);
}

TEST_CASE("build rejects an index out of range")
{
    Mesh mesh = generate_handkerchief();
    mesh.triangles[3][1] = 9999;
    CHECK_THROWS_AS(Topology::build(mesh), Error);
}

TEST_CASE("garments: topology invariants and the published panel counts" * doctest::test_suite("external"))
{
    FINESSE_REQUIRE_SHARED_DATA(data);
    // Panel counts stated with the data (the Berkeley T-shirt has 6, the shirt 14).
    const std::map<std::string, int> panels = {{"berkeley/tshirt-coarse.obj", 6}, {"berkeley/tshirt-iso.obj", 6},
                                               {"berkeley/shirt-coarse.obj", 14}, {"berkeley/shirt-iso.obj", 14},
                                               {"codim-ipc/dress_knife_stage.obj", 14}};
    int files = 0;
    for (const auto& folder : {data / "garments", data / "cloth"})
        for (const auto& entry : std::filesystem::recursive_directory_iterator(folder)) {
            if (entry.path().extension() != ".obj") continue;
            ++files;
            const std::string rel = std::filesystem::relative(entry.path(), folder).generic_string();
            CAPTURE(rel);
            const Mesh mesh = read_obj(entry.path());
            const Topology topo = Topology::build(mesh);
            check_invariants(mesh, topo);
            if (panels.count(rel)) CHECK(topo.panel_count == panels.at(rel));
            const ValidationReport report = validate(mesh);
            // The polo's 11 non-manifold edges are in the data (its README says so).
            if (rel == "diffavatar/polo.obj") CHECK(report.count(IssueCode::NON_MANIFOLD_EDGE) == 11);
            else CHECK(report.ok());
        }
    CHECK(files >= 10);
}

TEST_CASE("topology: mark_rings marks the vertices within k mesh edges, and only those")
{
    HandkerchiefOptions o;
    o.n = 6;
    const Mesh mesh = generate_handkerchief(o);
    const Topology topo = Topology::build(mesh);
    const int32_t n = mesh.vertex_count();
    // Distances by edges from vertex 17, breadth first over the edge list.
    std::vector<int32_t> distance(n, -1);
    distance[17] = 0;
    for (bool changed = true; changed;) {
        changed = false;
        for (const EdgeKey& e : topo.edges)
            for (int s = 0; s < 2; ++s) {
                const int32_t a = e[s], b = e[1 - s];
                if (distance[a] >= 0 && (distance[b] < 0 || distance[b] > distance[a] + 1)) {
                    distance[b] = distance[a] + 1;
                    changed = true;
                }
            }
    }
    for (const int32_t rings : {0, 1, 2, 3}) {
        CAPTURE(rings);
        std::vector<uint8_t> marked(n, 0);
        mark_rings(topo, {17}, rings, marked);
        for (int32_t v = 0; v < n; ++v) CHECK((marked[v] != 0) == (distance[v] <= rings));
    }
}
