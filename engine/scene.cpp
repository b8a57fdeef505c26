#include "engine/scene.hpp"

#include "geometry/atomic_file.hpp"
#include "geometry/error.hpp"
#include "geometry/obj_io.hpp"
#include "geometry/topology.hpp"
#include "geometry/validate.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <set>

namespace finesse {
namespace {

/// A number as a message shows it (%g).
std::string format_double(double value)
{
    char text[32];
    std::snprintf(text, sizeof text, "%g", value);
    return text;
}

using nlohmann::json;

const char* type_name(const json& j)
{
    switch (j.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return "a boolean";
    case json::value_t::string: return "a string";
    case json::value_t::array: return "an array";
    case json::value_t::object: return "an object";
    case json::value_t::binary: return "binary";
    case json::value_t::discarded: return "discarded";
    default: return "a number";
    }
}

/// Reads one JSON object field by field, remembering which keys it used so
/// that finish() can reject the rest by their JSON path.
class ObjectReader {
public:
    ObjectReader(const json& j, const std::string& file, std::string path) : j_(j), file_(file), path_(std::move(path))
    {
        if (!j_.is_object()) fail_at(path_, std::string("expected an object, got ") + type_name(j_));
    }

    [[noreturn]] void fail_at(const std::string& path, const std::string& problem) const
    {
        throw Error(file_ + ": " + (path.empty() ? "/" : path) + ": " + problem);
    }
    [[noreturn]] void fail(const std::string& key, const std::string& problem) const { fail_at(at(key), problem); }
    std::string at(const std::string& key) const { return path_ + "/" + key; }
    const std::string& path() const { return path_; }
    const std::string& file() const { return file_; }

    bool has(const std::string& key) const { return j_.contains(key); }
    const json& raw() const { return j_; }

    const json* get(const std::string& key)
    {
        used_.insert(key);
        const auto it = j_.find(key);
        return it == j_.end() ? nullptr : &*it;
    }

    double number(const std::string& key, double fallback)
    {
        const json* v = get(key);
        if (!v) return fallback;
        if (!v->is_number()) fail(key, std::string("expected a number, got ") + type_name(*v));
        const double d = v->get<double>();
        if (!std::isfinite(d)) fail(key, "expected a finite number");
        return d;
    }
    double positive(const std::string& key, double fallback)
    {
        const double d = number(key, fallback);
        if (!(d > 0)) fail(key, "must be > 0");
        return d;
    }
    int64_t integer(const std::string& key, int64_t fallback, int64_t lo, int64_t hi)
    {
        const json* v = get(key);
        if (!v) return fallback;
        if (!v->is_number_integer()) fail(key, std::string("expected an integer, got ") + type_name(*v));
        if (v->is_number_unsigned() && v->get<uint64_t>() > static_cast<uint64_t>(INT64_MAX))
            fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
        const int64_t i = v->get<int64_t>();
        if (i < lo || i > hi) fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
        return i;
    }
    bool boolean(const std::string& key, bool fallback)
    {
        const json* v = get(key);
        if (!v) return fallback;
        if (!v->is_boolean()) fail(key, std::string("expected true or false, got ") + type_name(*v));
        return v->get<bool>();
    }
    std::string string(const std::string& key, const std::string& fallback)
    {
        const json* v = get(key);
        if (!v) return fallback;
        if (!v->is_string()) fail(key, std::string("expected a string, got ") + type_name(*v));
        return v->get<std::string>();
    }
    Vec3 vec3(const std::string& key, const Vec3& fallback)
    {
        const json* v = get(key);
        if (!v) return fallback;
        if (!v->is_array() || v->size() != 3) fail(key, "expected an array of 3 numbers");
        Vec3 out;
        for (int k = 0; k < 3; ++k) {
            if (!(*v)[k].is_number() || !std::isfinite((*v)[k].get<double>()))
                fail_at(at(key) + "/" + std::to_string(k), "expected a finite number");
            out[k] = (*v)[k].get<double>();
        }
        return out;
    }
    const json& array(const std::string& key)
    {
        static const json EMPTY = json::array();
        const json* v = get(key);
        if (!v) return EMPTY;
        if (!v->is_array()) fail(key, std::string("expected an array, got ") + type_name(*v));
        return *v;
    }
    ObjectReader object(const std::string& key)
    {
        static const json EMPTY = json::object();
        const json* v = get(key);
        return ObjectReader(v ? *v : EMPTY, file_, at(key));
    }

    /// Throws on the first key (in key order) that no getter asked for.
    void finish() const
    {
        for (const auto& [key, value] : j_.items())
            if (!used_.count(key)) fail(key, "unknown key");
    }

private:
    const json& j_;
    const std::string& file_;
    std::string path_;
    std::set<std::string> used_;
};

/// `text` with each `${NAME}` replaced by the value of the environment
/// variable NAME (a letter or '_', then letters, digits or '_'); a '$' not
/// followed by '{' is kept. An unset or empty variable, or a malformed
/// reference, is an error at `key` of `r`.
std::string expand_variables(const std::string& text, const ObjectReader& r, const std::string& key)
{
    std::string out;
    for (std::size_t i = 0; i < text.size(); ++i) {
        if (text[i] != '$' || i + 1 >= text.size() || text[i + 1] != '{') {
            out += text[i];
            continue;
        }
        const std::size_t close = text.find('}', i + 2);
        const std::string name = close == std::string::npos ? std::string() : text.substr(i + 2, close - i - 2);
        const bool valid = !name.empty() && !std::isdigit(static_cast<unsigned char>(name[0])) &&
                           std::all_of(name.begin(), name.end(),
                                       [](unsigned char c) { return std::isalnum(c) || c == '_'; });
        if (!valid)
            r.fail(key, "malformed variable reference at character " + std::to_string(i) +
                            " (expected ${NAME}, NAME of letters, digits and '_')");
        const char* value = std::getenv(name.c_str());
        if (!value) r.fail(key, "environment variable " + name + " is not set");
        if (!*value) r.fail(key, "environment variable " + name + " is empty");
        out += value;
        i = close;
    }
    return out;
}

/// A file name at `key`: variables expanded, resolved against `base`.
std::filesystem::path file_name(ObjectReader& r, const std::string& key, const std::string& fallback,
                                const std::filesystem::path& base)
{
    return base / expand_variables(r.string(key, fallback), r, key);
}

/// A "transform" object: scale (a number or [sx, sy, sz], each > 0),
/// rotation (degrees about x, y, z), translation (metres).
Transform read_transform(ObjectReader r)
{
    Transform t;
    if (const json* scale = r.get("scale")) {
        if (scale->is_number()) {
            t.scale = Vec3::Constant(r.positive("scale", 1.0));
        } else if (scale->is_array()) {
            t.scale = r.vec3("scale", t.scale);
            for (int k = 0; k < 3; ++k)
                if (!(t.scale[k] > 0)) r.fail_at(r.at("scale") + "/" + std::to_string(k), "must be > 0");
        } else {
            r.fail("scale", std::string("expected a number or an array of 3 numbers, got ") + type_name(*scale));
        }
    }
    t.rotation = r.vec3("rotation", t.rotation);
    t.translation = r.vec3("translation", t.translation);
    r.finish();
    return t;
}

HandkerchiefOptions read_sheet(ObjectReader& r, HandkerchiefOptions o)
{
    o.n = static_cast<int32_t>(r.integer("n", o.n, 1, 4096));
    o.size = r.positive("size", o.size);
    o.jitter = r.number("jitter", o.jitter);
    if (!(o.jitter >= 0 && o.jitter <= 0.24)) r.fail("jitter", "must be in [0, 0.24]");
    if (const json* seed = r.get("seed")) {
        if (!seed->is_number_unsigned()) r.fail("seed", "expected an integer in [0, 2^64 - 1]");
        o.seed = seed->get<uint64_t>();
    }
    return o;
}

GeneratorSpec read_generator(ObjectReader r)
{
    const std::string kind = r.string("kind", "");
    GeneratorSpec spec;
    if (kind == "handkerchief") {
        HandkerchiefOptions o = read_sheet(r, {});
        o.label = r.string("label", o.label);
        if (!is_valid_group_name(o.label))
            r.fail("label", "a label must be non-empty, on one line, without '#' or surrounding spaces");
        spec = o;
    } else if (kind == "two-handkerchiefs") {
        TwoHandkerchiefsOptions o;
        o.sheet = read_sheet(r, o.sheet);
        o.gap = r.number("gap", o.gap);
        o.angle = r.number("angle", o.angle);
        spec = o;
    } else if (kind == "exploded-handkerchief") {
        ExplodedHandkerchiefOptions o;
        o.sheet = read_sheet(r, o.sheet);
        o.r0 = r.number("r0", o.r0);
        if (o.r0 < 0) r.fail("r0", "must be >= 0");
        o.central_fraction = r.number("central_fraction", o.central_fraction);
        if (!(o.central_fraction >= 0 && o.central_fraction <= 1)) r.fail("central_fraction", "must be in [0, 1]");
        o.all = r.boolean("all", o.all);
        o.sheets = static_cast<int32_t>(r.integer("sheets", o.sheets, 1, 2));
        o.gap = r.number("gap", o.gap);
        spec = o;
    } else if (kind == "tube") {
        TubeOptions o;
        o.columns = static_cast<int32_t>(r.integer("columns", o.columns, 2, 4096));
        o.rows = static_cast<int32_t>(r.integer("rows", o.rows, 1, 4096));
        o.width = r.positive("width", o.width);
        o.height = r.positive("height", o.height);
        spec = o;
    } else if (kind == "tangle") {
        TangleOptions o;
        const std::string type = r.string("type", to_string(o.kind));
        static const std::set<std::string> TYPES{"closed", "cross", "eight", "ll", "bibi", "bbii", "bli"};
        if (!TYPES.count(type))
            r.fail("type", "expected one of closed, cross, eight, ll, bibi, bbii, bli; got '" + type + "'");
        o.kind = parse_tangle_kind(type);
        o.n = static_cast<int32_t>(r.integer("n", o.n, 8, 1024));
        if (o.n % 2 != 0) r.fail("n", "must be even");
        o.size = r.positive("size", o.size);
        spec = o;
    } else {
        r.fail("kind",
               "expected one of handkerchief, two-handkerchiefs, exploded-handkerchief, tube, tangle; got '" + kind + "'");
    }
    r.finish();
    return spec;
}

Material read_material(ObjectReader r, const std::filesystem::path& base)
{
    Material m;
    if (r.has("preset")) {
        // A name, or an ARCSim/Berkeley material file (*.json, relative to the scene).
        const std::string preset = r.string("preset", "cotton");
        const bool file = preset.size() > 5 && preset.ends_with(".json");
        const std::filesystem::path path = file ? file_name(r, "preset", "", base) : std::filesystem::path();
        try {
            m = file ? read_arcsim_material(path) : material_preset(preset);
        } catch (const Error& e) {
            r.fail("preset", e.what());
        }
    }
    m.density = r.positive("density", m.density);
    m.stretch = r.positive("stretch", m.stretch);
    m.shear = r.positive("shear", m.shear);
    m.bending = r.positive("bending", m.bending);
    m.damping = r.number("damping", m.damping);
    if (m.damping < 0) r.fail("damping", "must be >= 0");
    r.finish();
    return m;
}

/// `r`'s "keyframes": times >= 0 and increasing, translation and rotation.
std::vector<Keyframe> read_keyframes(ObjectReader& r)
{
    std::vector<Keyframe> keyframes;
    const json& keys = r.array("keyframes");
    for (std::size_t i = 0; i < keys.size(); ++i) {
        ObjectReader k(keys[i], r.file(), r.at("keyframes") + "/" + std::to_string(i));
        Keyframe key;
        if (!k.has("time")) k.fail("time", "missing");
        key.time = k.number("time", 0.0);
        if (key.time < 0) k.fail("time", "must be >= 0");
        if (!keyframes.empty() && key.time <= keyframes.back().time) k.fail("time", "keyframe times must increase");
        key.translation = k.vec3("translation", key.translation);
        key.rotation = k.vec3("rotation", key.rotation);
        k.finish();
        keyframes.push_back(key);
    }
    return keyframes;
}

/// `r`'s array `key` of vertex indices (each >= 0).
std::vector<int32_t> read_vertices(ObjectReader& r, const std::string& key)
{
    std::vector<int32_t> vertices;
    const json& list = r.array(key);
    for (std::size_t i = 0; i < list.size(); ++i) {
        if (!list[i].is_number_integer() || list[i].get<int64_t>() < 0 || list[i].get<int64_t>() > INT32_MAX)
            r.fail_at(r.at(key) + "/" + std::to_string(i), "expected a vertex index >= 0");
        vertices.push_back(list[i].get<int32_t>());
    }
    return vertices;
}

ClothSpec read_cloth(ObjectReader r, const std::filesystem::path& base)
{
    ClothSpec c;
    const bool has_mesh = r.has("mesh"), has_generate = r.has("generate");
    if (has_mesh == has_generate) r.fail_at(r.path(), "give exactly one of \"mesh\" and \"generate\"");
    if (has_mesh) {
        if (r.string("mesh", "").empty()) r.fail("mesh", "empty file name");
        c.mesh = file_name(r, "mesh", "", base);
    } else {
        c.generate = read_generator(r.object("generate"));
    }
    c.material = read_material(r.object("material"), base);
    c.pinned = read_vertices(r, "pinned");
    const json& drags = r.array("drags");
    for (std::size_t i = 0; i < drags.size(); ++i) {
        ObjectReader d(drags[i], r.file(), r.at("drags") + "/" + std::to_string(i));
        PinDrag drag;
        drag.vertices = read_vertices(d, "vertices");
        if (drag.vertices.empty()) d.fail("vertices", "a drag needs at least one vertex");
        drag.keyframes = read_keyframes(d);
        if (drag.keyframes.empty()) d.fail("keyframes", "a drag needs at least one keyframe");
        d.finish();
        c.drags.push_back(std::move(drag));
    }
    ObjectReader labels = r.object("labels");
    for (const auto& [key, value] : labels.raw().items()) {
        // Canonical decimal only: "0", "12"; not "00", " 1" or "+1".
        int64_t panel = -1;
        const bool digits = !key.empty() && key.size() <= 9 && std::all_of(key.begin(), key.end(), ::isdigit) &&
                            (key.size() == 1 || key[0] != '0');
        if (digits) panel = std::stoll(key);
        if (panel < 0 || panel > INT32_MAX) labels.fail(key, "expected a panel index as the key");
        const std::string label = labels.string(key, "");
        if (!is_valid_group_name(label))
            labels.fail(key, "a label must be non-empty, on one line, without '#' or surrounding spaces");
        c.labels.emplace_back(static_cast<int32_t>(panel), label);
    }
    labels.finish();
    const json& creases = r.array("creases");
    for (std::size_t i = 0; i < creases.size(); ++i) {
        ObjectReader cr(creases[i], r.file(), r.at("creases") + "/" + std::to_string(i));
        const json* edge = cr.get("edge");
        if (!edge || !edge->is_array() || edge->size() != 2 || !(*edge)[0].is_number_integer() ||
            !(*edge)[1].is_number_integer() || (*edge)[0].get<int64_t>() < 0 || (*edge)[1].get<int64_t>() < 0 ||
            (*edge)[0].get<int64_t>() > INT32_MAX || (*edge)[1].get<int64_t>() > INT32_MAX)
            cr.fail("edge", "expected [a, b], two vertex indices");
        const double angle = cr.number("angle", 0.0);
        if (std::abs(angle) > 180) cr.fail("angle", "must be in [-180, 180] degrees");
        cr.finish();
        c.creases.push_back({(*edge)[0].get<int32_t>(), (*edge)[1].get<int32_t>(), angle * std::numbers::pi / 180.0});
    }
    if (r.has("transform")) c.transform = read_transform(r.object("transform"));
    r.finish();
    return c;
}

ObstacleSpec read_obstacle(ObjectReader r, const std::filesystem::path& base)
{
    ObstacleSpec o;
    if (r.string("mesh", "").empty()) r.fail("mesh", "an obstacle needs a mesh file");
    o.mesh = file_name(r, "mesh", "", base);
    o.keyframes = read_keyframes(r);
    o.thickness = r.number("thickness", o.thickness);
    if (o.thickness < 0) r.fail("thickness", "must be >= 0");
    if (r.has("transform")) o.transform = read_transform(r.object("transform"));
    r.finish();
    return o;
}

/// A cloth without design uv takes its planar projection as the rest shape:
/// that is only right for a flat sheet, so every edge must keep its length.
void check_flat(const Mesh& mesh, const std::string& where)
{
    constexpr double FLATNESS_RELATIVE_TOLERANCE = 1e-9;  // of each edge's length
    for (int32_t t = 0; t < mesh.triangle_count(); ++t)
        for (int k = 0; k < 3; ++k) {
            const int32_t a = mesh.triangles[t][k], b = mesh.triangles[t][(k + 1) % 3];
            const double world = (mesh.x[a] - mesh.x[b]).norm();
            const double uv = (mesh.uv_original[mesh.uv_triangles[t][k]] - mesh.uv_original[mesh.uv_triangles[t][(k + 1) % 3]]).norm();
            if (std::abs(world - uv) > FLATNESS_RELATIVE_TOLERANCE * world)
                throw Error(where + ": triangle " + std::to_string(t) +
                            ": no texture coordinates and the mesh is not flat in an axis plane, so it has no rest shape");
        }
}

} // namespace

Scene parse_scene(const std::string& text, const std::string& name, const std::filesystem::path& base_dir)
{
    json j;
    try {
        // Reject duplicate keys (nlohmann keeps the last one silently).
        std::vector<std::set<std::string>> keys;
        std::string duplicate;
        const json::parser_callback_t check_keys = [&](int depth, json::parse_event_t event, json& parsed) {
            if (event == json::parse_event_t::object_start) keys.resize(static_cast<std::size_t>(depth) + 1), keys[depth].clear();
            if (event == json::parse_event_t::key && depth >= 1) {
                auto& seen = keys.at(static_cast<std::size_t>(depth) - 1);
                if (!seen.insert(parsed.get<std::string>()).second && duplicate.empty())
                    duplicate = parsed.get<std::string>();
            }
            return true;
        };
        j = json::parse(text, check_keys);
        if (!duplicate.empty()) throw Error(name + ": duplicate key \"" + duplicate + "\"");
    } catch (const json::exception& e) {
        // nlohmann's message: "[json.exception.parse_error.101] parse error at line 3, column 5: ..."
        std::string what = e.what();
        if (const auto p = what.find("] "); p != std::string::npos) what = what.substr(p + 2);
        throw Error(name + ": invalid JSON: " + what);
    }
    ObjectReader r(j, name, "");
    Scene scene;
    scene.source = name;
    const json& cloths = r.array("cloths");
    for (std::size_t i = 0; i < cloths.size(); ++i)
        scene.cloths.push_back(read_cloth(ObjectReader(cloths[i], name, "/cloths/" + std::to_string(i)), base_dir));
    if (scene.cloths.empty()) r.fail("cloths", "a scene needs at least one cloth");
    const json& obstacles = r.array("obstacles");
    for (std::size_t i = 0; i < obstacles.size(); ++i)
        scene.obstacles.push_back(
            read_obstacle(ObjectReader(obstacles[i], name, "/obstacles/" + std::to_string(i)), base_dir));
    scene.gravity = r.vec3("gravity", scene.gravity);
    scene.dt = r.positive("dt", scene.dt);
    scene.steps = static_cast<int32_t>(r.integer("steps", scene.steps, 0, INT32_MAX));

    ObjectReader in = r.object("integrator");
    try {
        scene.integrator.integrator = parse_integrator(in.string("method", to_string(scene.integrator.integrator)));
    } catch (const Error& e) {
        in.fail("method", e.what());
    }
    scene.integrator.newton_iterations =
        static_cast<int32_t>(in.integer("newton_iterations", scene.integrator.newton_iterations, 1, 1000));
    scene.integrator.newton_tolerance = in.positive("newton_tolerance", scene.integrator.newton_tolerance);
    ObjectReader linear = in.object("linear_solve");
    LinearSolveOptions& lo = scene.integrator.linear_solve;
    try {
        lo.reuse = parse_factorization_reuse(linear.string("reuse", to_string(lo.reuse)));
    } catch (const Error& e) {
        linear.fail("reuse", e.what());
    }
    lo.pcg_tolerance = linear.positive("pcg_tolerance", lo.pcg_tolerance);
    if (lo.pcg_tolerance >= 1) linear.fail("pcg_tolerance", "must be in (0, 1)");
    lo.pcg_max_iterations = static_cast<int32_t>(linear.integer("pcg_max_iterations", lo.pcg_max_iterations, 1, 10000));
    lo.pcg_refactor_iterations =
        static_cast<int32_t>(linear.integer("pcg_refactor_iterations", lo.pcg_refactor_iterations, 0, 10000));
    lo.split_rows = linear.integer("split_rows", lo.split_rows, 0, std::numeric_limits<int32_t>::max());
    linear.finish();
    in.finish();

    ObjectReader col = r.object("collision");
    CollisionOptions& co = scene.collision.options;
    scene.collision.enabled = col.boolean("enabled", scene.collision.enabled);
    scene.collision.self_collision_after = static_cast<int32_t>(
        col.integer("self_collision_after", scene.collision.self_collision_after, 0, std::numeric_limits<int32_t>::max()));
    co.thickness = col.positive("thickness", co.thickness);
    co.min_separation_fraction = col.positive("min_separation_fraction", co.min_separation_fraction);
    if (co.min_separation_fraction > 1) col.fail("min_separation_fraction", "must be in (0, 1]");
    co.friction = col.number("friction", co.friction);
    if (co.friction < 0) col.fail("friction", "must be >= 0");
    co.proximity_iterations =
        static_cast<int32_t>(col.integer("proximity_iterations", co.proximity_iterations, 0, 1000));
    co.impulse_iterations = static_cast<int32_t>(col.integer("impulse_iterations", co.impulse_iterations, 0, 1000));
    co.inelastic_iterations =
        static_cast<int32_t>(col.integer("inelastic_iterations", co.inelastic_iterations, 0, 1000));
    co.zone_iterations = static_cast<int32_t>(col.integer("zone_iterations", co.zone_iterations, 0, 1000));
    scene.collision.contact_stiffness = col.number("contact_stiffness", scene.collision.contact_stiffness);
    if (!(scene.collision.contact_stiffness >= 0)) col.fail("contact_stiffness", "must be >= 0");
    if (col.has("energy_guard")) scene.collision.energy_guard = col.boolean("energy_guard", false);
    if (col.has("relax_response")) scene.collision.relax_response = col.boolean("relax_response", false);
    col.finish();

    ObjectReader d = r.object("dch");
    // The names are read first, so that a wrong type is reported once.
    const std::string method = d.string("method", to_string(scene.dch.method));
    try {
        scene.dch.method = parse_dch_method(method);
    } catch (const Error& e) {
        d.fail("method", e.what());
    }
    if (d.has("gamma")) {
        const double gamma = d.number("gamma", 0.0);
        if (!(gamma > 0 && gamma < 1)) d.fail("gamma", "must be in (0, 1)");
        scene.dch.gamma = gamma;
    }
    scene.dch.eps_rg_relative = d.positive("eps_rg", scene.dch.eps_rg_relative);
    scene.dch.eps_ccd = d.positive("eps_ccd", scene.dch.eps_ccd);
    const std::string fan_rule = d.string("fan_rule", to_string(scene.dch.fan_rule));
    try {
        scene.dch.fan_rule = parse_fan_rule(fan_rule);
    } catch (const Error& e) {
        d.fail("fan_rule", e.what());
    }
    const std::string guard = d.string("green_guard", to_string(scene.dch.green_guard));
    try {
        scene.dch.green_guard = parse_green_guard(guard);
    } catch (const Error& e) {
        d.fail("green_guard", e.what());
    }
    scene.dch.analysis_every =
        static_cast<int32_t>(d.integer("analysis_every", scene.dch.analysis_every, 1, INT32_MAX));
    if (d.has("max_lag")) {
        const double lag = d.number("max_lag", scene.dch.max_lag);
        if (!(lag >= 1)) d.fail("max_lag", "must be at least 1");
        scene.dch.max_lag = lag;
    }
    scene.dch.ll_corridors = d.boolean("ll_corridors", scene.dch.ll_corridors);
    // A factor: finite and at least 1.
    const auto factor = [&d](const char* key, double fallback) {
        if (!d.has(key)) return fallback;
        const double value = d.number(key, fallback);
        if (!(value >= 1) || !std::isfinite(value)) d.fail(key, "must be a number >= 1");
        return value;
    };
    scene.dch.loop_bending = factor("loop_bending", scene.dch.loop_bending);
    scene.dch.loop_bending_rings =
        static_cast<int32_t>(d.integer("loop_bending_rings", scene.dch.loop_bending_rings, 1, 100));
    scene.dch.loop_bending_growth = factor("loop_bending_growth", scene.dch.loop_bending_growth);
    scene.dch.loop_bending_patience =
        static_cast<int32_t>(d.integer("loop_bending_patience", scene.dch.loop_bending_patience, 1, 100000));
    if (d.has("loop_bending_max")) {
        const double max = d.number("loop_bending_max", scene.dch.loop_bending_max);
        if (!std::isfinite(max)) d.fail("loop_bending_max", "must be a finite number");
        scene.dch.loop_bending_max = max;
    }
    if (!(scene.dch.loop_bending_max >= scene.dch.loop_bending))
        d.fail(d.has("loop_bending_max") ? "loop_bending_max" : "loop_bending",
               "loop_bending_max (" + format_double(scene.dch.loop_bending_max) + ") must be at least loop_bending (" +
                   format_double(scene.dch.loop_bending) + ")");
    d.finish();

    ObjectReader o = r.object("output");
    scene.output.directory = file_name(o, "directory", "out", base_dir);
    scene.output.frames = o.boolean("frames", scene.output.frames);
    scene.output.every = static_cast<int32_t>(o.integer("every", scene.output.every, 1, INT32_MAX));
    scene.output.stats = o.boolean("stats", scene.output.stats);
    o.finish();
    r.finish();
    return scene;
}

Keyframe obstacle_pose(const ObstacleSpec& obstacle, double time) { return keyframe_pose(obstacle.keyframes, time); }

Keyframe keyframe_pose(const std::vector<Keyframe>& keys, double time)
{
    if (keys.empty()) return Keyframe{};
    if (time <= keys.front().time) return keys.front();
    if (time >= keys.back().time) return keys.back();
    const auto next = std::upper_bound(keys.begin(), keys.end(), time,
                                       [](double t, const Keyframe& k) { return t < k.time; });
    const Keyframe& a = *(next - 1);
    const Keyframe& b = *next;
    const double s = (time - a.time) / (b.time - a.time);
    Keyframe pose;
    pose.time = time;
    pose.translation = a.translation + s * (b.translation - a.translation);
    pose.rotation = a.rotation + s * (b.rotation - a.rotation);
    return pose;
}

Vec3 apply_pose(const Keyframe& pose, const Vec3& p)
{
    return rotation_xyz_degrees(pose.rotation) * p + pose.translation;
}

Scene read_scene(const std::filesystem::path& path)
{
    return parse_scene(read_file(path), path.string(), path.parent_path());
}

Scene default_scene()
{
    Scene scene;
    scene.source = "";
    ClothSpec cloth;
    HandkerchiefOptions sheet;
    cloth.generate = sheet;
    cloth.pinned = {handkerchief_top_left(sheet.n), handkerchief_top_right(sheet.n)};
    scene.cloths.push_back(cloth);
    scene.output.directory = "finesse-out";
    return scene;
}

Scene untangling_demo_scene(uint64_t seed)
{
    Scene scene = default_scene();
    ExplodedHandkerchiefOptions exploded;
    exploded.sheet.seed = seed;
    const int32_t n = exploded.sheet.n;
    scene.cloths[0].generate = exploded;
    scene.cloths[0].pinned = {0, n, handkerchief_top_left(n), handkerchief_top_right(n)};
    scene.gravity = Vec3::Zero();
    scene.dch.method = DchMethod::ESEF;
    scene.steps = 80;
    return scene;
}

LoadedScene load_scene(const Scene& scene)
{
    const std::string file = scene.source.empty() ? std::string("default scene") : scene.source.string();
    LoadedScene loaded{scene, {}, {}};
    for (std::size_t i = 0; i < scene.cloths.size(); ++i) {
        const ClothSpec& spec = scene.cloths[i];
        const std::string where = file + ": /cloths/" + std::to_string(i);
        Mesh mesh;
        try {
            mesh = spec.generate ? generate(*spec.generate) : read_obj(spec.mesh);
        } catch (const Error& e) {
            throw Error(where + ": " + e.what());
        }
        const auto check_range = [&](const std::vector<int32_t>& vertices, const std::string& at) {
            for (std::size_t k = 0; k < vertices.size(); ++k)
                if (vertices[k] >= mesh.vertex_count())
                    throw Error(where + at + "/" + std::to_string(k) + ": vertex " + std::to_string(vertices[k]) +
                                " out of range (" + std::to_string(mesh.vertex_count()) + " vertices)");
        };
        check_range(spec.pinned, "/pinned");
        for (std::size_t d = 0; d < spec.drags.size(); ++d)
            check_range(spec.drags[d].vertices, "/drags/" + std::to_string(d) + "/vertices");
        const ValidationReport report = validate(mesh);
        for (const Issue& issue : report.issues)
            if (issue.severity == Severity::ERROR)
                throw Error(where + ": " + (spec.generate ? std::string("generated mesh") : spec.mesh.string()) +
                            ": " + issue.message);
        if (!mesh.has_design_uv) check_flat(mesh, where + ": " + spec.mesh.string());
        const Topology topo = Topology::build(mesh);
        for (std::size_t k = 0; k < spec.creases.size(); ++k) {
            const Crease& c = spec.creases[k];
            if (topo.find_edge(c.a, c.b) < 0)
                throw Error(where + "/creases/" + std::to_string(k) + ": (" + std::to_string(c.a) + ", " +
                            std::to_string(c.b) + ") is not an edge of the mesh");
        }
        mesh.creases.insert(mesh.creases.end(), spec.creases.begin(), spec.creases.end());
        for (std::size_t k = 0; k < spec.labels.size(); ++k) {
            const auto& [panel, label] = spec.labels[k];
            if (panel >= topo.panel_count)
                throw Error(where + "/labels/" + std::to_string(panel) + ": panel out of range (" +
                            std::to_string(topo.panel_count) + " panels)");
            // A label names every triangle of its panel (a group of its own).
            const int32_t group = mesh.group_index(label);
            mesh.triangle_group.resize(mesh.triangles.size(), -1);
            for (int32_t t : topo.panel_triangles[panel]) mesh.triangle_group[t] = group;
        }
        // After check_flat, which compares the file's world edges with the uv.
        for (Vec3& p : mesh.x) p = spec.transform.apply(p);
        loaded.cloths.push_back(std::move(mesh));
    }
    for (std::size_t i = 0; i < scene.obstacles.size(); ++i) {
        try {
            Mesh obstacle = read_obj(scene.obstacles[i].mesh);
            for (const Issue& issue : validate(obstacle).issues)
                if (issue.severity == Severity::ERROR) throw Error(scene.obstacles[i].mesh.string() + ": " + issue.message);
            for (Vec3& p : obstacle.x) p = scene.obstacles[i].transform.apply(p);
            loaded.obstacles.push_back(std::move(obstacle));
        } catch (const Error& e) {
            throw Error(file + ": /obstacles/" + std::to_string(i) + ": " + e.what());
        }
    }
    return loaded;
}

} // namespace finesse
