#include "engine/stats.hpp"

#include <nlohmann/json.hpp>

namespace finesse {

std::string stats_json_line(const StepStats& s)
{
    nlohmann::ordered_json j;
    j["step"] = s.step;
    j["time"] = s.time;
    nlohmann::ordered_json ms = nlohmann::ordered_json::object();
    for (const auto& [node, t] : s.node_ms) ms[node] = t;
    j["ms"] = ms;
    j["energy"] = {{"membrane", s.energy.membrane}, {"bending", s.energy.bending}, {"gravity", s.energy.gravity},
                   {"kinetic", s.energy.kinetic}, {"total", s.energy.total()}};
    j["max_velocity"] = s.max_velocity;
    j["refreshes"] = {{"triangles", s.refreshed.triangles}, {"hinges", s.refreshed.hinges}};
    j["newton_iterations"] = s.newton_iterations;
    j["symbolic_analyses"] = s.symbolic_analyses;
    j["contact_planes"] = s.contact_planes;
    j["factorizations"] = s.factorizations;
    j["pcg_iterations"] = s.pcg_iterations;
    const CollisionReport& c = s.collision;
    j["collision"] = {{"vertex_face_candidates", c.vertex_face_candidates},
                      {"edge_edge_candidates", c.edge_edge_candidates},
                      {"grown_primitives", c.broad_phase.grown_primitives},
                      {"added_candidates", c.broad_phase.added},
                      {"obstacle_trees_built", c.broad_phase.obstacle_trees_built},
                      {"requeries", c.broad_phase.requeries},
                      {"tests", c.tests},
                      {"results_kept", c.results_kept},
                      {"apart_by_motion", c.apart_by_motion},
                      {"apart_by_plane", c.apart_by_plane},
                      {"ccd_queries", c.ccd_queries},
                      {"ccd_boxes", c.ccd_boxes},
                      {"ccd_budget_exhausted", c.ccd_budget_exhausted},
                      {"proximity_passes", c.proximity_passes},
                      {"proximity_impulses", c.proximity_impulses},
                      {"collision_impulses", c.collision_impulses},
                      {"impulse_passes", c.impulse_passes},
                      {"inelastic_passes", c.inelastic_passes},
                      {"inelastic_zones", c.inelastic_zones},
                      {"inelastic_sweeps", c.inelastic_sweeps},
                      {"inelastic_unconverged", c.inelastic_unconverged},
                      {"zone_passes", c.zone_passes},
                      {"zones", c.zones},
                      {"zone_vertices", c.zone_vertices},
                      {"frozen_vertices", c.frozen_vertices},
                      {"carried_vertices", c.carried_vertices},
                      {"unresolved_pairs", c.unresolved_pairs},
                      {"close_start_pairs", c.close_start_pairs},
                      {"administrative_quit", c.administrative_quit},
                      {"ms", {{"broad_phase", c.broad_phase_ms},
                              {"narrow_phase", c.narrow_phase_ms},
                              {"response", c.response_ms}}}};
    const RelaxationReport& rx = s.relaxation;
    j["collision"]["relaxation"] = {{"ran", rx.ran},
                                    {"held_vertices", rx.held_vertices},
                                    {"potential_drop", rx.potential_drop},
                                    {"first_response_ms", rx.first_response_ms},
                                    {"solve_ms", rx.solve_ms}};
    const EnergyGuardReport& g = s.energy_guard;
    j["collision"]["energy_guard"] = {{"ran", g.ran},
                                      {"scale", g.scale},
                                      {"start_energy", g.start_energy},
                                      {"response_energy", g.response_energy},
                                      {"end_energy", g.end_energy},
                                      {"ms", s.energy_guard_ms}};
    nlohmann::ordered_json skips = nlohmann::ordered_json::object();
    for (const auto& [node, n] : s.skips) skips[node] = n;
    j["skips"] = skips;
    if (s.dch.enabled) {
        const DchStepReport& d = s.dch;
        nlohmann::ordered_json types = nlohmann::ordered_json::object();
        for (const char* t : {"CLOSED", "CROSS", "EIGHT", "LL", "BIBI", "BBII", "BLI"}) types[t] = d.intersections_by_type.at(t);
        nlohmann::ordered_json dch = {{"intersecting_pairs", d.intersecting_pairs},
                                      {"paths", d.paths},
                                      {"intersections_by_type", types},
                                      {"red_vertices", d.red_vertices},
                                      {"out_most_red_vertices", d.out_most_red_vertices},
                                      {"red_star_triangles", d.red_star_triangles},
                                      {"corridor_vertices", d.corridor_vertices},
                                      {"boosted_hinges", d.boosted_hinges},
                                      {"loop_bending_factor", d.loop_bending_factor}};
        // The method's counters: ESEF's at the top level (as before the
        // untangling seam), every other method's in its own object.
        nlohmann::ordered_json counters = nlohmann::ordered_json::object();
        for (const auto& [key, value] : d.counters.values) counters[key] = value;
        if (d.counters.group.empty()) dch.update(counters);
        else dch[d.counters.group] = counters;
        if (d.green_check.ran)
            dch["green_check"] = {{"redos", d.green_check.redos},
                                  {"guarded_vertices", d.green_check.guarded_vertices},
                                  {"turned_red", d.green_check.turned_red}};
        dch["analysis"] = to_string(d.analysis_source);
        dch["analysis_ms"] = {{"broad_phase", d.analysis.broad_phase_ms},
                              {"pair_tests", d.analysis.pair_tests_ms},
                              {"paths", d.analysis.paths_ms},
                              {"coloring", d.analysis.coloring_ms}};
        j["dch"] = dch;
    }
    return j.dump();
}

} // namespace finesse
