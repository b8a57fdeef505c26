// ESEF on sewn panels (thesis 4.5, Appendix A): the rudimentary tangles
// with their sheet cut into two panels through the tangle, so that the
// out-most red vertices lie on the seam.
#include "engine/simulation.hpp"
#include "geometry/topology.hpp"
#include "geometry/validate.hpp"
#include "tests/dch/baseline_checks.hpp"
#include "tests/support.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <map>

using namespace finesse;

namespace {

/// Cuts `mesh` along the uv line where coordinate `axis` (0: u, 1: v) is
/// `at`: the triangles whose uv centre lies beyond it get their own uv
/// vertices, placed by a rotation by `angle` and a shift of `offset` (a
/// rigid map: the rest shape is unchanged), so that every panel the line
/// crosses becomes two. The world mesh stays as it is, sewn along the cut.
void cut_into_panels(Mesh& mesh, int axis, double at, double angle, const Vec2& offset)
{
    const double c = std::cos(angle), s = std::sin(angle);
    const auto place = [&](const Vec2& p) -> Vec2 { return Vec2(c * p.x() - s * p.y(), s * p.x() + c * p.y()) + offset; };
    std::map<int32_t, int32_t> moved;  // uv vertex -> its copy beyond the cut
    for (Tri& t : mesh.uv_triangles) {
        const Vec2 centre = (mesh.uv_original[t[0]] + mesh.uv_original[t[1]] + mesh.uv_original[t[2]]) / 3;
        if (centre[axis] < at) continue;
        for (int32_t& u : t) {
            auto [it, fresh] = moved.try_emplace(u, mesh.uv_vertex_count());
            if (fresh) {
                mesh.uv_original.push_back(place(mesh.uv_original[u]));
                mesh.uv_current.push_back(mesh.uv_original.back());
            }
            u = it->second;
        }
    }
    // Drop the uv vertices no triangle uses any more (those wholly beyond).
    std::vector<uint8_t> used(mesh.uv_original.size(), 0);
    for (const Tri& t : mesh.uv_triangles)
        for (const int32_t u : t) used[u] = 1;
    std::vector<int32_t> renumber(mesh.uv_original.size(), -1);
    std::vector<Vec2> original, current;
    for (std::size_t u = 0; u < used.size(); ++u)
        if (used[u]) {
            renumber[u] = static_cast<int32_t>(original.size());
            original.push_back(mesh.uv_original[u]);
            current.push_back(mesh.uv_current[u]);
        }
    for (Tri& t : mesh.uv_triangles)
        for (int32_t& u : t) u = renumber[u];
    mesh.uv_original = std::move(original);
    mesh.uv_current = std::move(current);
}

} // namespace

TEST_CASE("ESEF on sewn panels: rudimentary tangles cut along their out-most red vertices resolve, pulling across the seam")
{
    // Thesis 6.2's setting as in the single-panel test (zero gravity, two
    // corners held). The cuts: EIGHT's out-most red vertices all lie on the
    // row v = 0.25 and BBII's on the column u = 0.925 (the second sheet's),
    // so the cut along them puts every one on the seam; the others are cut
    // through their sheet's middle column (u = 0.25) or, for the two-sheet
    // CLOSED, through both sheets' middle row (v = 0.25). (These tangles
    // also resolve with every subject on the seam skipped, as before pulls
    // across panels: m-CCH's crossings and the pulls off the seam suffice.
    // What this test holds is that the pulls across the seam happen, keep
    // thesis 4.4's conditions, and come home.)
    struct Cut {
        TangleKind kind;
        int axis;
        double at;
        int limit;
    };
    for (const Cut& cut : {Cut{TangleKind::EIGHT, 1, 0.25, 40}, Cut{TangleKind::BBII, 0, 0.925, 150},
                           Cut{TangleKind::CLOSED, 1, 0.25, 40}, Cut{TangleKind::LL, 0, 0.25, 40},
                           Cut{TangleKind::CROSS, 0, 0.25, 40}}) {
        CAPTURE(to_string(cut.kind));
        LoadedScene loaded = load_scene(test::tangle_scene(cut.kind, DchMethod::ESEF));
        Mesh& mesh = loaded.cloths[0];
        const std::size_t panels = Topology::build(mesh).panel_labels.size();
        cut_into_panels(mesh, cut.axis, cut.at, 0.6, Vec2(2, -1));
        const Topology topology = Topology::build(mesh);
        REQUIRE(topology.panel_labels.size() > panels);
        REQUIRE(!topology.seam_vertices.empty());
        REQUIRE(topology.darts.empty());
        REQUIRE(validate(mesh).ok());

        Simulation sim(std::move(loaded));
        int64_t red = std::numeric_limits<int64_t>::max(), seam_pulls = 0, seam_skips = 0;
        int clean_at = -1;
        for (int step = 1; step <= cut.limit && clean_at < 0; ++step) {
            const StepStats& s = sim.step();
            CAPTURE(step);
            CHECK(s.dch.red_vertices <= red);  // thesis 4.4: no green vertex turns red
            if (s.dch.green_check.ran) CHECK(s.dch.green_check.turned_red == 0);
            red = s.dch.red_vertices;
            seam_pulls += s.dch.counters.at("seam_pulls");
            seam_skips += s.dch.counters.at("seam_skips");
            if (s.dch.intersecting_pairs == 0) clean_at = step;
        }
        MESSAGE(std::string(to_string(cut.kind)) << ": clean after " << clean_at << " steps, " << seam_pulls
                                                 << " operations across the seam");
        REQUIRE(clean_at > 0);
        CHECK(seam_pulls > 0);
        CHECK(seam_skips == 0);
        // The revokes take every uv vertex home, copies on the seam included.
        for (int k = 0; k < 30; ++k) sim.step();
        CHECK(sim.last_analysis()->paths.pairs.empty());
        CHECK(sim.cloth_mesh(0).uv_current == sim.cloth_mesh(0).uv_original);
    }
}

TEST_CASE("examples/tshirt-tangled-on-body.json: ESEF clears every non-BLI intersection of the tangled T-shirt and pulls across its seams" *
          doctest::test_suite("external"))
{
    // Measured (docs/benchmarks.md, "A tangled T-shirt on the body"): the
    // tangle made by 30 steps without cloth-cloth collision holds CLOSED,
    // LL and BBII intersections and 6 BLIs; ESEF clears all but the BLIs
    // by step 92, with about a quarter of its operations across seams and
    // none skipped. The test allows 150 steps.
    FINESSE_REQUIRE_SHARED_DATA(data);
    ::setenv("FINESSE_DATA", data.string().c_str(), 1);
    Scene scene = read_scene(std::filesystem::path(FINESSE_SOURCE_DIR) / "examples" / "tshirt-tangled-on-body.json");
    scene.output.frames = scene.output.stats = false;
    Simulation sim(load_scene(scene));
    int64_t red = std::numeric_limits<int64_t>::max(), seam_pulls = 0, seam_skips = 0, made = 0;
    int clear_at = -1;
    for (int step = 1; step <= 150 && clear_at < 0; ++step) {
        const StepStats& s = sim.step();
        CAPTURE(step);
        if (step <= 31) {
            red = std::numeric_limits<int64_t>::max();
            made = std::max(made, s.dch.intersecting_pairs);
            continue;
        }
        CHECK(s.dch.red_vertices <= red);  // thesis 4.4, once ESEF runs
        red = s.dch.red_vertices;
        seam_pulls += s.dch.counters.at("seam_pulls");
        seam_skips += s.dch.counters.at("seam_skips");
        int64_t non_bli = 0;
        for (const auto& [type, count] : s.dch.intersections_by_type)
            if (type != "BLI") non_bli += count;
        if (non_bli == 0) clear_at = step;
    }
    MESSAGE("tangle of " << made << " pairs; every non-BLI intersection gone at step " << clear_at << ", "
                         << seam_pulls << " operations across seams");
    CHECK(made > 50);
    CHECK(clear_at > 0);
    CHECK(seam_pulls > 0);
    CHECK(seam_skips == 0);
}
