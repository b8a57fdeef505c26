#include "dch/intersection_analysis.hpp"

#include <chrono>

namespace finesse {

namespace {

double milliseconds_since(std::chrono::steady_clock::time_point start)
{
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

} // namespace

IntersectionAnalysis analyze_intersections(const Mesh& mesh, const Topology& topology,
                                           const ColoringOptions& coloring)
{
    IntersectionAnalysis analysis;
    auto start = std::chrono::steady_clock::now();
    const BoxTree tree = triangle_tree(mesh);
    analysis.timings.broad_phase_ms = milliseconds_since(start);

    start = std::chrono::steady_clock::now();
    PairIntersections found = intersect_overlapping_triangles(mesh, topology, tree, analysis.candidate_pairs);
    analysis.timings.pair_tests_ms = milliseconds_since(start);

    start = std::chrono::steady_clock::now();
    analysis.paths = trace_intersection_paths(mesh, topology, std::move(found));
    analysis.timings.paths_ms = milliseconds_since(start);

    start = std::chrono::steady_clock::now();
    analysis.coloring = color_intersections(mesh, topology, analysis.paths, coloring);
    analysis.timings.coloring_ms = milliseconds_since(start);
    return analysis;
}

PairIntersections intersect_all_triangle_pairs(const Mesh& mesh, const Topology& topology)
{
    std::vector<IndexPair> all;
    const auto n = static_cast<int32_t>(mesh.triangles.size());
    for (int32_t i = 0; i < n; ++i)
        for (int32_t j = i + 1; j < n; ++j) {
            const auto& a = topology.triangle_edges[i];
            const auto& b = topology.triangle_edges[j];
            bool adjacent = false;
            for (const int32_t e : a)
                adjacent |= e == b[0] || e == b[1] || e == b[2];
            if (!adjacent)
                all.emplace_back(i, j);
        }
    return intersect_triangle_pairs(mesh, all);
}

} // namespace finesse
