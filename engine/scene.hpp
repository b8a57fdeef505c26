#pragma once
// A scene: what to simulate, read from a JSON file (docs/scene-format.md).

#include "dch/settings.hpp"
#include "geometry/generate.hpp"
#include "geometry/mesh.hpp"
#include "geometry/transform.hpp"
#include "solver/collision_handler.hpp"
#include "solver/implicit_solver.hpp"
#include "solver/material.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace finesse {

/// A rigid pose at a time (of an obstacle, or of a drag's vertices): rotation
/// about x, then y, then z (degrees, about the mesh's origin), then
/// translation (metres).
struct Keyframe {
    double time = 0.0;  ///< seconds
    Vec3 translation = Vec3::Zero();
    Vec3 rotation = Vec3::Zero();  ///< degrees about x, y, z
};

/// Cloth vertices moved along a path, as a user drags them (thesis 6.7): held
/// like pinned ones, each at its initial position moved by the keyframes'
/// pose at the end of the step (linear between keyframes, held before the
/// first and after the last, as an obstacle's).
struct PinDrag {
    std::vector<int32_t> vertices;
    std::vector<Keyframe> keyframes;  ///< at least one, times increasing
};

/// One cloth: a mesh file or a generator, its material, pins and design data.
struct ClothSpec {
    std::filesystem::path mesh;              ///< OBJ file (resolved against the scene's folder), or
    std::optional<GeneratorSpec> generate;   ///< a generated mesh (exactly one of the two)
    Material material;
    std::vector<int32_t> pinned;             ///< world vertex ids held at their initial position
    std::vector<PinDrag> drags;              ///< vertex sets moved along keyframed paths
    /// Panel labels that override the OBJ groups: (panel index, label).
    std::vector<std::pair<int32_t, std::string>> labels;
    std::vector<Crease> creases;             ///< design crease rest angles (radians in the Mesh)
    /// Places the mesh in the world when the scene is loaded. It moves the
    /// world positions only: the rest shape (uv, metres) is the design's, so
    /// a scale other than 1 starts the cloth stretched (> 1) or compressed.
    Transform transform;
};

/// A triangle mesh the cloth collides with: static, or moved by keyframes
/// (linear interpolation between them, held before the first and after the last).
struct ObstacleSpec {
    std::filesystem::path mesh;
    std::vector<Keyframe> keyframes;  ///< strictly increasing times; empty = static
    double thickness = 2e-3;          ///< cloth-body separation, metres
    /// Places the mesh in the world when the scene is loaded; the keyframe
    /// poses apply after it (about the world origin).
    Transform transform;
};

/// The obstacle's pose at `time`: keyframes interpolated linearly, held
/// before the first and after the last (identity without keyframes).
Keyframe obstacle_pose(const ObstacleSpec& obstacle, double time);
/// The pose `keyframes` give at `time` (interpolated; identity if there are none).
Keyframe keyframe_pose(const std::vector<Keyframe>& keyframes, double time);
/// `p` moved by `pose` (rotation about x, then y, then z, then translation).
Vec3 apply_pose(const Keyframe& pose, const Vec3& p);

/// Collision handling settings (solver/collision_handler.hpp).
struct CollisionSpec {
    bool enabled = true;          ///< false: the cloth passes through itself and bodies
    CollisionOptions options;
    /// Stiffness of the obstacle contact planes of the solve, times each
    /// vertex's inertia (ImplicitSolver::set_contact_planes); 0: none.
    double contact_stiffness = 100.0;
    /// On a step whose intersection analysis found intersecting pairs:
    /// shorten the certified motion until the step's energy is at most its
    /// start's (solver/energy_guard.hpp), so that collision handling never
    /// creates energy while a tangle is undone. Unset: on with ESEF, off
    /// with the other methods (whose measured outcomes are without it).
    std::optional<bool> energy_guard;
    /// On such a step: after the response, one more Newton step with the
    /// vertices it moved held along its corrections (ImplicitSolver::relax),
    /// then the response again on the relaxed motion. Unset: as
    /// energy_guard.
    std::optional<bool> relax_response;
    /// Cloth-cloth pairs pass through each other on the first this many
    /// steps (bodies still collide) and the DCH method waits for them: a
    /// tangle maker (thesis 6.4, "deliberately disabling self-collision
    /// handling for a few time steps"). 0: collide from the first step.
    int32_t self_collision_after = 0;

    /// The two stages in force with DCH method `method`.
    bool guards_energy(DchMethod method) const { return energy_guard.value_or(method == DchMethod::ESEF); }
    bool relaxes_response(DchMethod method) const { return relax_response.value_or(method == DchMethod::ESEF); }
};

struct OutputSpec {
    std::filesystem::path directory;  ///< resolved against the scene's folder; default "out"
    bool frames = true;               ///< write an OBJ per output frame
    int32_t every = 1;                ///< write every n-th step
    bool stats = true;                ///< write stats.jsonl
};

struct Scene {
    std::filesystem::path source;  ///< the file it was read from ("" if built in code)
    std::vector<ClothSpec> cloths;
    std::vector<ObstacleSpec> obstacles;
    Vec3 gravity{0.0, -9.81, 0.0};  ///< m/s^2
    double dt = 0.02;               ///< s
    int32_t steps = 100;
    IntegratorOptions integrator;
    CollisionSpec collision;
    DchSettings dch;
    OutputSpec output;
};

/// Parses scene JSON. `name` is the file name used in errors; file names
/// (mesh, material file, output folder) have their `${NAME}` references
/// replaced by the environment variable NAME (unset or empty: an error) and,
/// when relative, are resolved against `base_dir`. Throws finesse::Error, one line naming
/// the JSON path: `scene.json: /cloths/0/material/densty: unknown key`.
Scene parse_scene(const std::string& text, const std::string& name, const std::filesystem::path& base_dir);

/// Reads a scene file (parse_scene with the file's folder as base).
Scene read_scene(const std::filesystem::path& path);

/// The built-in default scene: a 14 x 14 handkerchief pinned at its two top
/// corners, cotton, 100 steps of 0.02 s, output to "finesse-out".
Scene default_scene();

/// The untangling demo (`finesse demo`, with seed 1): an exploded
/// handkerchief (thesis 6.3: a 14 x 14 sheet whose central area is thrown
/// into a ball of radius 0.125 m), its four corners held, zero gravity,
/// ESEF, 80 steps of 0.02 s, output to "finesse-out".
Scene untangling_demo_scene(uint64_t seed = 1);

/// A scene's cloth meshes, loaded, labelled and creased, ready to simulate.
struct LoadedScene {
    Scene scene;
    std::vector<Mesh> cloths;
    std::vector<Mesh> obstacles;
};

/// Reads or generates every mesh of `scene`, applies labels and creases, and
/// checks what needs the meshes: pinned and crease vertex ids in range,
/// creases on edges, label panels in range, and validate() without errors.
/// Then moves each mesh's world positions by its `transform` (a cloth's uv
/// is left as it is). Obstacles are returned in their transformed rest
/// pose, before any keyframe.
/// Throws finesse::Error naming the scene file and JSON path, or the mesh.
LoadedScene load_scene(const Scene& scene);

} // namespace finesse
