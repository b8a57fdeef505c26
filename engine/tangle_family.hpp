#pragma once
// The untangling family of issue 18 item 2: seeded exploded-handkerchief
// scenes drawn across the meshes and scenes ESEF must untangle without
// having been tuned on them (docs/benchmarks.md, "The tangle family").
// `finesse generate tangle-family` writes one as a scene file and
// `finesse-bench --untangle-family` runs many.

#include "engine/scene.hpp"

#include <cstdint>
#include <string>

namespace finesse {

/// The family's ranges. Every draw is uniform over them (the continuous
/// values rounded to TANGLE_FAMILY_DECIMALS decimals, so that the scene
/// file reads back as the same doubles).
struct TangleFamilyRanges {
    int32_t min_cells = 10, max_cells = 30;         ///< cells per side
    double min_jitter = 0.1, max_jitter = 0.24;     ///< of a cell, for a jittered mesh (half the draws; the rest regular)
    double min_ball = 0.15, max_ball = 0.3;         ///< ball radius r0 over the side length
    double min_central = 0.5, max_central = 0.8;    ///< central explosion: central_fraction (of the half side)
    double min_dt = 0.01, max_dt = 0.04;            ///< s
    double size = 0.5;                              ///< side length, metres (thesis 6.3's sheet)
    double gap = 0.05;                              ///< two sheets: metres between their centres along z
    int32_t steps = 300;                            ///< the scene's step count (the benchmark's limit)
    /// Draws of the positions tried before giving up on a seed (a BLI at the
    /// start or no intersection at all redraws).
    int32_t max_attempts = 64;
};

inline constexpr int TANGLE_FAMILY_DECIMALS = 3;

/// How the sheet is thrown: its central area (thesis 6.3), or every interior
/// vertex (the whole sheet but its boundary; thesis 6.8 also throws the
/// boundary, which gives BLIs by construction, outside ESEF's claim).
enum class Explosion { CENTRAL, WHOLE_SHEET };

/// "central" or "whole-sheet".
const char* to_string(Explosion explosion);

/// One draw of the family: its parameters and the scene built from them.
struct TangleFamilyDraw {
    uint64_t seed = 0;        ///< the family seed it was drawn with
    int32_t attempts = 0;     ///< position draws made (1 + the redraws for a BLI or an untangled start)
    int32_t bli_redraws = 0;  ///< redraws because the analysis found a BLI
    int32_t cells = 0;        ///< per side
    bool jittered = false;
    double jitter = 0;        ///< of a cell (0: regular)
    int32_t sheets = 1;       ///< 1 or 2
    int32_t held_corners = 2; ///< per sheet: the two top corners, or all four
    Explosion explosion = Explosion::CENTRAL;
    double central_fraction = 1;  ///< 1 for WHOLE_SHEET
    double ball_fraction = 0;     ///< r0 over the side
    double dt = 0;                ///< s
    bool gravity = false;         ///< (0, -9.81, 0) m/s^2, in the sheet's plane, or none
    int64_t intersecting_pairs = 0;  ///< at the start (the accepted draw's analysis)
    Scene scene;                  ///< ESEF, `steps` steps, output folder "out"
};

/// Draws family member `seed`. Deterministic: the same seed and ranges give
/// the same draw on every platform. The parameters come from one random
/// stream of the seed; the mesh's positions from a sheet seed drawn from the
/// same stream, redrawn (parameters kept) while the intersection analysis
/// of the start finds a BLI or no intersecting pair. Throws finesse::Error
/// naming the seed when no draw of `ranges.max_attempts` is usable.
TangleFamilyDraw draw_tangle_family(uint64_t seed, const TangleFamilyRanges& ranges = {});

/// The draw's scene as a scene file (docs/scene-format.md), which `finesse
/// run` reads back into the same scene; keys in a fixed order, so the same
/// draw gives the same bytes.
std::string tangle_family_scene_json(const TangleFamilyDraw& draw);

/// One line naming the draw's parameters, for listings and errors:
/// "seed 7: 2 sheets, 23 cells, jittered 0.15, 4 corners held, central 0.62, ball 0.21, dt 0.025 s, gravity".
std::string describe(const TangleFamilyDraw& draw);

} // namespace finesse
