#pragma once
// `finesse check`: what a scene holds and how its initial state intersects
// (cloth vertices inside bodies, cloth-body and cloth-cloth triangle
// pairs), as text or JSON (schema in docs/cli.md).

#include "engine/scene.hpp"

#include <nlohmann/json.hpp>

#include <ostream>
#include <string>

namespace finesse {

/// The summary and the start's intersections of `loaded` (read from the
/// file `name`): each cloth against each obstacle at time 0 (its keyframe
/// pose then), each cloth with itself and each pair of cloths.
/// Deterministic: the same scene gives the same report.
nlohmann::json check_report(const LoadedScene& loaded, const std::string& name);

/// The human-readable form of check_report().
void print_check_report(std::ostream& out, const nlohmann::json& report);

/// True when the report has a cloth vertex inside a body or an
/// intersecting cloth-body pair (`finesse check` then exits 4).
bool starts_with_body_intersections(const nlohmann::json& report);

} // namespace finesse
