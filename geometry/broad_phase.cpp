#include "geometry/broad_phase.hpp"

#include "geometry/error.hpp"

#include <embree3/rtcore.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

namespace finesse {
namespace {

/// One Embree device for the process, created on first use.
RTCDevice device()
{
    static const std::unique_ptr<RTCDeviceTy, void (*)(RTCDevice)> instance(rtcNewDevice(nullptr), rtcReleaseDevice);
    if (!instance) throw Error("broad phase: cannot create an Embree device");
    return instance.get();
}

float down(double v) { return std::nextafter(static_cast<float>(v), -std::numeric_limits<float>::infinity()); }
float up(double v) { return std::nextafter(static_cast<float>(v), std::numeric_limits<float>::infinity()); }

void bounds_callback(const RTCBoundsFunctionArguments* args)
{
    const Aabb& box = static_cast<const Aabb*>(args->geometryUserPtr)[args->primID];
    // float(v) may round either way: one more float step outward keeps the box conservative.
    *args->bounds_o = RTCBounds{down(box.lo.x()), down(box.lo.y()), down(box.lo.z()), 0.f,
                                up(box.hi.x()),   up(box.hi.y()),   up(box.hi.z()),   0.f};
}

/// A scene of one user geometry whose primitives are `boxes`.
RTCScene build_scene(const std::vector<Aabb>& boxes)
{
    RTCScene scene = rtcNewScene(device());
    RTCGeometry geometry = rtcNewGeometry(device(), RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(geometry, static_cast<unsigned>(boxes.size()));
    rtcSetGeometryUserData(geometry, const_cast<Aabb*>(boxes.data()));
    rtcSetGeometryBoundsFunction(geometry, bounds_callback, nullptr);
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene, geometry);
    rtcReleaseGeometry(geometry);
    rtcCommitScene(scene);
    if (rtcGetDeviceError(device()) != RTC_ERROR_NONE) {
        rtcReleaseScene(scene);
        throw Error("broad phase: Embree could not build the BVH");
    }
    return scene;
}

struct Collected {
    tbb::enumerable_thread_specific<std::vector<IndexPair>> pairs;
};

void collide_callback(void* user, RTCCollision* collisions, unsigned int count)
{
    auto& local = static_cast<Collected*>(user)->pairs.local();
    for (unsigned int i = 0; i < count; ++i)
        local.emplace_back(static_cast<int32_t>(collisions[i].primID0), static_cast<int32_t>(collisions[i].primID1));
}

/// Joins the threads' pairs, keeps those that `keep` (after `normalize`),
/// sorted and unique. The sort is parallel: at 100k triangles a flat sheet
/// gives over a million reported pairs.
template <class Normalize, class Keep>
std::vector<IndexPair> finish(Collected& collected, Normalize normalize, Keep keep, PairOrder order = PairOrder::SORTED)
{
    std::vector<IndexPair> out;
    for (auto& local : collected.pairs)
        for (IndexPair p : local) {
            p = normalize(p);
            if (keep(p)) out.push_back(p);
        }
    if (order == PairOrder::ANY) return out;
    tbb::parallel_sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

} // namespace

Aabb bounding_box(std::span<const Vec3> points, double inflation)
{
    if (points.empty()) throw Error("bounding_box: no points");
    if (!(inflation >= 0)) throw Error("bounding_box: inflation must be >= 0");
    Aabb box{points.front(), points.front()};
    for (const Vec3& p : points) {
        box.lo = box.lo.cwiseMin(p);
        box.hi = box.hi.cwiseMax(p);
    }
    for (int k = 0; k < 3; ++k) {
        box.lo[k] = std::nextafter(box.lo[k] - inflation, -std::numeric_limits<double>::infinity());
        box.hi[k] = std::nextafter(box.hi[k] + inflation, std::numeric_limits<double>::infinity());
    }
    return box;
}

Aabb swept_triangle_box(const Vec3& a_t0, const Vec3& b_t0, const Vec3& c_t0, const Vec3& a_t1, const Vec3& b_t1,
                        const Vec3& c_t1, double inflation)
{
    const std::array<Vec3, 6> corners{a_t0, b_t0, c_t0, a_t1, b_t1, c_t1};
    return bounding_box(corners, inflation);
}

BoxTree::BoxTree(std::vector<Aabb> boxes) : boxes_(std::move(boxes))
{
    if (!boxes_.empty()) scene_ = build_scene(boxes_);
}

BoxTree::~BoxTree()
{
    if (scene_) rtcReleaseScene(static_cast<RTCScene>(scene_));
}

std::vector<IndexPair> overlapping_pairs(const BoxTree& tree, PairOrder order)
{
    if (tree.size() < 2) return {};
    Collected collected;
    const auto scene = static_cast<RTCScene>(tree.scene_);
    rtcCollide(scene, scene, collide_callback, &collected);
    // Embree reports both orders (and may report self pairs): each as
    // (min, max), kept when the double boxes overlap, then deduplicated.
    const std::vector<Aabb>& boxes = tree.boxes();
    return finish(
        collected, [](const IndexPair& p) { return IndexPair(std::min(p.first, p.second), std::max(p.first, p.second)); },
        [&](const IndexPair& p) { return p.first != p.second && boxes[p.first].overlaps(boxes[p.second]); }, order);
}

std::vector<IndexPair> overlapping_pairs(const BoxTree& a, const BoxTree& b, PairOrder order)
{
    if (a.size() == 0 || b.size() == 0) return {};
    Collected collected;
    rtcCollide(static_cast<RTCScene>(a.scene_), static_cast<RTCScene>(b.scene_), collide_callback, &collected);
    return finish(
        collected, [](const IndexPair& p) { return p; },
        [&](const IndexPair& p) { return a.boxes()[p.first].overlaps(b.boxes()[p.second]); }, order);
}

std::vector<IndexPair> overlapping_pairs(std::span<const Aabb> boxes)
{
    return overlapping_pairs(BoxTree(std::vector<Aabb>(boxes.begin(), boxes.end())));
}

std::vector<IndexPair> overlapping_pairs(std::span<const Aabb> boxes_a, std::span<const Aabb> boxes_b)
{
    return overlapping_pairs(BoxTree(std::vector<Aabb>(boxes_a.begin(), boxes_a.end())),
                             BoxTree(std::vector<Aabb>(boxes_b.begin(), boxes_b.end())));
}

std::vector<IndexPair> overlapping_pairs_brute_force(std::span<const Aabb> boxes)
{
    std::vector<IndexPair> out;
    for (std::size_t i = 0; i < boxes.size(); ++i)
        for (std::size_t j = i + 1; j < boxes.size(); ++j)
            if (boxes[i].overlaps(boxes[j])) out.emplace_back(static_cast<int32_t>(i), static_cast<int32_t>(j));
    return out;
}

std::vector<IndexPair> overlapping_pairs_brute_force(std::span<const Aabb> boxes_a, std::span<const Aabb> boxes_b)
{
    std::vector<IndexPair> out;
    for (std::size_t i = 0; i < boxes_a.size(); ++i)
        for (std::size_t j = 0; j < boxes_b.size(); ++j)
            if (boxes_a[i].overlaps(boxes_b[j])) out.emplace_back(static_cast<int32_t>(i), static_cast<int32_t>(j));
    return out;
}

} // namespace finesse
