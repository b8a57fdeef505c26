#include "solver/obstacle_contacts.hpp"

#include "geometry/distance.hpp"
#include "geometry/error.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace finesse {

ObstacleContacts::ObstacleContacts(std::vector<Tri> triangles) : triangles_(std::move(triangles)) {}

ObstacleContacts::~ObstacleContacts() = default;

std::vector<ContactPlane> ObstacleContacts::find(std::span<const Vec3> x, std::span<const Vec3> v,
                                                 std::span<const uint8_t> free, const std::vector<Vec3>& obstacle_x0,
                                                 const std::vector<Vec3>& obstacle_x1, double dt, const Vec3& gravity,
                                                 double separation)
{
    if (x.size() != v.size() || x.size() != free.size() || obstacle_x0.size() != obstacle_x1.size())
        throw Error("obstacle contacts: one position, velocity and flag per vertex, and the obstacles' at both ends");
    if (triangles_.empty() || x.empty()) return {};
    // 1. The obstacle triangles' boxes over the step, their tree kept while
    //    the obstacles stay where they were.
    const bool moved = obstacle_x0 != obstacle_x1;
    if (!tree_ || moved || tree_x_ != obstacle_x1) {
        std::vector<Aabb> boxes(triangles_.size());
        for (std::size_t t = 0; t < triangles_.size(); ++t) {
            const Tri& k = triangles_[t];
            boxes[t] = swept_triangle_box(obstacle_x0[k[0]], obstacle_x0[k[1]], obstacle_x0[k[2]], obstacle_x1[k[0]],
                                          obstacle_x1[k[1]], obstacle_x1[k[2]], 0.0);
        }
        tree_ = std::make_unique<BoxTree>(std::move(boxes));
        tree_x_ = moved ? std::vector<Vec3>{} : obstacle_x1;
        ++trees_built_;
    }

    // 2. Each free vertex's search box: as far as its inertial motion and
    //    twice the separation reach.
    const double fall = dt * dt * gravity.norm();
    std::vector<double> reach(x.size(), -1.0);
    std::vector<Aabb> boxes;
    std::vector<int32_t> vertex_of;
    for (std::size_t i = 0; i < x.size(); ++i) {
        if (!free[i]) continue;
        reach[i] = 2.0 * separation + dt * v[i].norm() + fall;
        const std::array<Vec3, 2> p{x[i], x[i]};
        boxes.push_back(bounding_box(p, reach[i]));
        vertex_of.push_back(static_cast<int32_t>(i));
    }
    const BoxTree vertices(std::move(boxes));
    const std::vector<IndexPair> pairs = overlapping_pairs(vertices, *tree_, PairOrder::SORTED);

    // 3. Per vertex, its closest obstacle triangle among those (the lowest
    //    index on a tie); a plane if the inertial motion comes near it.
    std::vector<std::size_t> first(vertex_of.size() + 1, pairs.size());
    for (std::size_t k = pairs.size(); k-- > 0;) first[pairs[k].first] = k;
    for (std::size_t j = vertex_of.size(); j-- > 0;) first[j] = std::min(first[j], first[j + 1]);
    std::vector<ContactPlane> planes(vertex_of.size());
    std::vector<uint8_t> found(vertex_of.size(), 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vertex_of.size(), 256), [&](const auto& range) {
        for (std::size_t j = range.begin(); j != range.end(); ++j) {
            const int32_t i = vertex_of[j];
            double best = INFINITY;
            int32_t best_t = -1;
            Eigen::Vector3d weights = Eigen::Vector3d::Zero();
            for (std::size_t k = first[j]; k < pairs.size() && pairs[k].first == static_cast<int32_t>(j); ++k) {
                const Tri& t = triangles_[pairs[k].second];
                const PointTriangleResult r =
                    point_triangle_distance(x[i], obstacle_x0[t[0]], obstacle_x0[t[1]], obstacle_x0[t[2]]);
                if (r.squared_distance < best) {
                    best = r.squared_distance;
                    best_t = pairs[k].second;
                    weights = r.weights;
                }
            }
            if (best_t < 0) continue;
            const Tri& t = triangles_[best_t];
            const auto at = [&](const std::vector<Vec3>& p) {
                return Vec3(weights[0] * p[t[0]] + weights[1] * p[t[1]] + weights[2] * p[t[2]]);
            };
            // The closest point where the obstacle takes it by the end of the step.
            const Vec3 end = at(obstacle_x1);
            const double distance = std::sqrt(best);
            // Near: within the vertex's reach plus the closest point's own
            // motion, so that an obstacle moving into the cloth is seen
            // before it arrives.
            if (!(distance > 0) || distance > reach[i] + (end - at(obstacle_x0)).norm()) continue;
            const Vec3 n = (x[i] - at(obstacle_x0)) / distance;
            const Vec3 inertial = x[i] + dt * v[i] + dt * dt * gravity;
            if (n.dot(inertial - end) >= 2.0 * separation) continue;
            planes[j] = {i, n, n.dot(end) + separation};
            found[j] = 1;
        }
    });
    std::vector<ContactPlane> out;
    for (std::size_t j = 0; j < planes.size(); ++j)
        if (found[j]) out.push_back(planes[j]);
    return out;
}

} // namespace finesse
