#pragma once
// `finesse analyze`: the intersection analysis of a mesh, as text or JSON
// (schema in docs/cli.md).

#include "dch/intersection_analysis.hpp"

#include <nlohmann/json.hpp>

#include <ostream>
#include <string>

namespace finesse {

/// Pairs, paths, intersections and coloring of `analysis` (of `mesh`,
/// named `name`). Deterministic: no timings.
nlohmann::json analysis_report(const Mesh& mesh, const Topology& topology, const IntersectionAnalysis& analysis,
                               const std::string& name);

/// The human-readable form: counts, one line per path (at most
/// `max_paths`), and the stage timings of `analysis`.
void print_analysis_report(std::ostream& out, const nlohmann::json& report, const IntersectionAnalysis& analysis,
                           int max_paths = 20);

} // namespace finesse
