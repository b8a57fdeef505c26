#include "tools/check_report.hpp"

#include "geometry/body_intersections.hpp"
#include "geometry/point_in_surface.hpp"
#include "geometry/topology.hpp"

namespace finesse {
namespace {

nlohmann::json pairs_json(const std::vector<IndexPair>& pairs)
{
    nlohmann::json out = nlohmann::json::array();
    for (const IndexPair& p : pairs) out.push_back({p.first, p.second});
    return out;
}

TriangleSoup soup(const Mesh& mesh) { return {mesh.x, mesh.triangles}; }

} // namespace

nlohmann::json check_report(const LoadedScene& loaded, const std::string& name)
{
    const Scene& s = loaded.scene;
    nlohmann::json report;
    report["scene"] = name;
    report["steps"] = s.steps;
    report["dt"] = s.dt;
    report["dch"] = {{"method", to_string(s.dch.method)}, {"gamma", s.dch.effective_gamma(s.dt)}};

    int64_t self_pairs = 0, between_pairs = 0, inside = 0, body_pairs = 0;
    nlohmann::json cloths = nlohmann::json::array();
    for (std::size_t i = 0; i < loaded.cloths.size(); ++i) {
        const Mesh& m = loaded.cloths[i];
        const std::vector<IndexPair> self = self_intersecting_triangle_pairs(soup(m));
        self_pairs += static_cast<int64_t>(self.size());
        cloths.push_back({{"vertices", m.vertex_count()},
                          {"triangles", m.triangle_count()},
                          {"panels", Topology::build(m).panel_count},
                          {"pinned", s.cloths[i].pinned.size()},
                          {"self_intersecting_pairs", pairs_json(self)}});
    }
    report["cloths"] = cloths;

    // Each obstacle where it is at time 0: its keyframe pose applied.
    std::vector<std::vector<Vec3>> posed(loaded.obstacles.size());
    nlohmann::json obstacles = nlohmann::json::array();
    for (std::size_t o = 0; o < loaded.obstacles.size(); ++o) {
        const Mesh& m = loaded.obstacles[o];
        const Keyframe pose = obstacle_pose(s.obstacles[o], 0.0);
        for (const Vec3& p : m.x) posed[o].push_back(apply_pose(pose, p));
        obstacles.push_back({{"vertices", m.vertex_count()},
                             {"triangles", m.triangle_count()},
                             {"keyframes", s.obstacles[o].keyframes.size()},
                             {"closed", is_closed_surface(m.triangles)}});
    }
    report["obstacles"] = obstacles;

    nlohmann::json cloth_body = nlohmann::json::array();
    for (std::size_t i = 0; i < loaded.cloths.size(); ++i)
        for (std::size_t o = 0; o < loaded.obstacles.size(); ++o) {
            const ClothBodyIntersections r =
                cloth_body_intersections(soup(loaded.cloths[i]), {posed[o], loaded.obstacles[o].triangles});
            inside += static_cast<int64_t>(r.inside_vertices.size());
            body_pairs += static_cast<int64_t>(r.intersecting_pairs.size());
            cloth_body.push_back({{"cloth", i},
                                  {"obstacle", o},
                                  {"inside_vertices", r.body_closed ? nlohmann::json(r.inside_vertices) : nlohmann::json()},
                                  {"intersecting_pairs", pairs_json(r.intersecting_pairs)}});
        }
    report["cloth_body"] = cloth_body;

    nlohmann::json cloth_cloth = nlohmann::json::array();
    for (std::size_t i = 0; i < loaded.cloths.size(); ++i)
        for (std::size_t j = i + 1; j < loaded.cloths.size(); ++j) {
            const std::vector<IndexPair> pairs =
                intersecting_triangle_pairs(soup(loaded.cloths[i]), soup(loaded.cloths[j]));
            between_pairs += static_cast<int64_t>(pairs.size());
            cloth_cloth.push_back({{"cloths", {i, j}}, {"intersecting_pairs", pairs_json(pairs)}});
        }
    report["cloth_cloth"] = cloth_cloth;

    report["counts"] = {{"inside_vertices", inside},
                        {"cloth_body_pairs", body_pairs},
                        {"cloth_self_pairs", self_pairs},
                        {"cloth_cloth_pairs", between_pairs}};
    report["clean_start"] = inside == 0 && body_pairs == 0;
    return report;
}

void print_check_report(std::ostream& out, const nlohmann::json& report)
{
    out << report["scene"].get<std::string>() << ": ok: " << report["cloths"].size() << " cloth(s), "
        << report["obstacles"].size() << " obstacle(s), " << report["steps"] << " steps of "
        << report["dt"].get<double>() << " s, DCH " << report["dch"]["method"].get<std::string>() << " (gamma "
        << report["dch"]["gamma"].get<double>() << ")\n";
    for (std::size_t i = 0; i < report["cloths"].size(); ++i) {
        const nlohmann::json& c = report["cloths"][i];
        out << "  cloth " << i << ": " << c["vertices"] << " vertices, " << c["triangles"] << " triangles, "
            << c["panels"] << " panel(s), " << c["pinned"] << " pinned, " << c["self_intersecting_pairs"].size()
            << " self-intersecting triangle pair(s)\n";
    }
    for (std::size_t o = 0; o < report["obstacles"].size(); ++o) {
        const nlohmann::json& b = report["obstacles"][o];
        out << "  obstacle " << o << ": " << b["vertices"] << " vertices, " << b["triangles"] << " triangles, "
            << b["keyframes"] << " keyframe(s), "
            << (b["closed"].get<bool>() ? "closed" : "not closed (no inside test)") << "\n";
    }
    for (const nlohmann::json& r : report["cloth_body"]) {
        out << "  at the start, cloth " << r["cloth"] << " / obstacle " << r["obstacle"] << ": ";
        if (r["inside_vertices"].is_null()) out << "inside test skipped (body not closed), ";
        else out << r["inside_vertices"].size() << " vertices inside, ";
        out << r["intersecting_pairs"].size() << " intersecting triangle pair(s)\n";
    }
    for (const nlohmann::json& r : report["cloth_cloth"])
        out << "  at the start, cloths " << r["cloths"][0] << " / " << r["cloths"][1] << ": "
            << r["intersecting_pairs"].size() << " intersecting triangle pair(s)\n";
    const nlohmann::json& n = report["counts"];
    if (report["clean_start"].get<bool>()) {
        if (!report["obstacles"].empty()) out << "no cloth-body intersection at the start\n";
    } else {
        out << "the scene starts with cloth-body intersections: " << n["inside_vertices"] << " vertices inside, "
            << n["cloth_body_pairs"] << " intersecting triangle pair(s)\n";
    }
}

bool starts_with_body_intersections(const nlohmann::json& report) { return !report["clean_start"].get<bool>(); }

} // namespace finesse
