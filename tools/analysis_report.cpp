#include "tools/analysis_report.hpp"

#include <array>
#include <map>

namespace finesse {

namespace {

nlohmann::json edge_json(const Topology& topology, int32_t edge)
{
    return nlohmann::json::array({topology.edges[edge][0], topology.edges[edge][1]});
}

nlohmann::json flagged(const std::vector<uint8_t>& flags)
{
    nlohmann::json ids = nlohmann::json::array();
    for (std::size_t i = 0; i < flags.size(); ++i)
        if (flags[i])
            ids.push_back(i);
    return ids;
}

/// "B", "L" or, for a crossing of an interior edge, "I" (only the interior
/// nodes of a path are such).
std::string end_kind(const Topology& topology, const IntersectionPaths& paths, const PathNode& node)
{
    if (node.kind == PathNode::Kind::LOOP_VERTEX)
        return "L";
    return topology.edge_triangles[paths.points[node.id].edge].size() == 1 ? "B" : "I";
}

} // namespace

nlohmann::json analysis_report(const Mesh& mesh, const Topology& topology, const IntersectionAnalysis& analysis,
                               const std::string& name)
{
    const IntersectionPaths& paths = analysis.paths;
    const Coloring& coloring = analysis.coloring;
    nlohmann::json report;
    report["mesh"] = name;
    report["vertices"] = mesh.vertex_count();
    report["triangles"] = mesh.triangle_count();

    nlohmann::json pairs = nlohmann::json::array();
    for (const IndexPair& p : paths.pairs)
        pairs.push_back({p.first, p.second});

    nlohmann::json path_list = nlohmann::json::array();
    std::map<std::string, int64_t> by_type;
    for (const IntersectionPath& path : paths.paths) {
        nlohmann::json points = nlohmann::json::array();
        for (const PathNode& node : path.nodes) {
            if (node.kind == PathNode::Kind::LOOP_VERTEX)
                points.push_back({{"loop_vertex", node.id}});
            else
                points.push_back({{"edge", edge_json(topology, paths.points[node.id].edge)},
                                  {"triangle", paths.points[node.id].triangle}});
        }
        nlohmann::json entry{{"type", to_string(path.type)},
                             {"intersection", path.intersection},
                             {"closed", path.closed},
                             {"points", points},
                             {"segments", path.segments},
                             {"side_a", path.side_a}};
        if (!path.closed)
            entry["ends"] = {end_kind(topology, paths, path.nodes.front()), end_kind(topology, paths, path.nodes.back())};
        path_list.push_back(std::move(entry));
    }
    nlohmann::json intersections = nlohmann::json::array();
    for (const Intersection& intersection : paths.intersections) {
        ++by_type[std::string(to_string(intersection.type))];
        intersections.push_back({{"type", to_string(intersection.type)},
                                 {"paths", intersection.paths},
                                 {"loop_vertices", intersection.loop_vertices}});
    }

    nlohmann::json red_edges = nlohmann::json::array();
    for (std::size_t e = 0; e < coloring.red_edges.size(); ++e)
        if (coloring.red_edges[e])
            red_edges.push_back(edge_json(topology, static_cast<int32_t>(e)));
    const nlohmann::json red_vertices = flagged(coloring.red_vertices);
    const nlohmann::json red_triangles = flagged(coloring.red_triangles);

    nlohmann::json type_counts = nlohmann::json::object();
    for (const IntersectionType t : {IntersectionType::CLOSED, IntersectionType::CROSS, IntersectionType::EIGHT,
                                     IntersectionType::LL, IntersectionType::BIBI, IntersectionType::BBII,
                                     IntersectionType::BLI})
        type_counts[std::string(to_string(t))] = by_type[std::string(to_string(t))];
    report["counts"] = {{"candidate_pairs", analysis.candidate_pairs},
                        {"intersecting_pairs", paths.pairs.size()},
                        {"points", paths.points.size()},
                        {"paths", paths.paths.size()},
                        {"intersections", paths.intersections.size()},
                        {"intersections_by_type", type_counts},
                        {"red_vertices", red_vertices.size()},
                        {"out_most_red_vertices", coloring.out_most_red_vertices.size()},
                        {"red_edges", red_edges.size()},
                        {"red_triangles", red_triangles.size()},
                        {"red_star_triangles", coloring.red_star_triangles.size()}};
    report["pairs"] = std::move(pairs);
    report["paths"] = std::move(path_list);
    report["intersections"] = std::move(intersections);
    report["coloring"] = {{"red_vertices", red_vertices},
                          {"out_most_red_vertices", coloring.out_most_red_vertices},
                          {"red_edges", red_edges},
                          {"red_triangles", red_triangles},
                          {"red_star_triangles", coloring.red_star_triangles}};
    return report;
}

void print_analysis_report(std::ostream& out, const nlohmann::json& report, const IntersectionAnalysis& analysis,
                           int max_paths)
{
    const nlohmann::json& counts = report["counts"];
    out << report["mesh"].get<std::string>() << ": " << report["vertices"] << " vertices, " << report["triangles"]
        << " triangles\n";
    out << "intersecting triangle pairs: " << counts["intersecting_pairs"] << " (of " << counts["candidate_pairs"]
        << " candidates), " << counts["points"] << " elementary points\n";
    out << "paths: " << counts["paths"] << " in " << counts["intersections"] << " intersection(s)";
    std::string sep = ": ";
    for (const auto& [type, n] : counts["intersections_by_type"].items())
        if (n.get<int64_t>() > 0) {
            out << sep << type << " " << n;
            sep = ", ";
        }
    out << "\n";
    const IntersectionPaths& paths = analysis.paths;
    const auto& list = report["paths"];
    for (std::size_t p = 0; p < list.size() && static_cast<int>(p) < max_paths; ++p) {
        const auto& path = list[p];
        out << "  path " << p << ": " << path["type"].get<std::string>() << " (intersection "
            << path["intersection"] << "), " << path["points"].size() << " points, ";
        if (path["closed"].get<bool>()) {
            out << "closed\n";
            continue;
        }
        const auto& nodes = paths.paths[p].nodes;
        const auto describe = [&](const nlohmann::json& point, const PathNode& node) {
            if (node.kind == PathNode::Kind::LOOP_VERTEX)
                return "L (vertex " + std::to_string(node.id) + ")";
            return "B (edge " + std::to_string(point["edge"][0].get<int>()) + "-" +
                   std::to_string(point["edge"][1].get<int>()) + " x triangle " +
                   std::to_string(point["triangle"].get<int>()) + ")";
        };
        out << "from " << describe(path["points"].front(), nodes.front()) << " to "
            << describe(path["points"].back(), nodes.back()) << "\n";
    }
    if (static_cast<int>(list.size()) > max_paths)
        out << "  ... " << list.size() - static_cast<std::size_t>(max_paths) << " more (see --json)\n";
    out << "coloring: " << counts["red_vertices"] << " red vertices (" << counts["out_most_red_vertices"]
        << " out-most), " << counts["red_edges"] << " red edges, " << counts["red_triangles"] << " red triangles, "
        << counts["red_star_triangles"] << " red* triangles\n";
    const IntersectionAnalysisTimings& t = analysis.timings;
    out << "time: broad phase " << t.broad_phase_ms << " ms, pair tests " << t.pair_tests_ms << " ms, paths "
        << t.paths_ms << " ms, coloring " << t.coloring_ms << " ms\n";
}

} // namespace finesse
