#include "geometry/transform.hpp"
#include "tests/support.hpp"

using namespace finesse;

TEST_CASE("transform: the identity changes nothing")
{
    const Transform t;
    CHECK(t.is_identity());
    CHECK(t.apply(Vec3(0.1, -2, 3)) == Vec3(0.1, -2, 3));
}

TEST_CASE("transform: rotation is about x, then y, then z")
{
    // Rx(90) takes y to z, then Ry(90) takes z to x; Rz(90) then takes x to y.
    CHECK((rotation_xyz_degrees({90, 90, 0}) * Vec3::UnitY() - Vec3::UnitX()).norm() < 1e-15);
    CHECK((rotation_xyz_degrees({90, 90, 90}) * Vec3::UnitY() - Vec3::UnitY()).norm() < 1e-15);
    // The other order would give something else: Ry(90) first keeps y, Rx(90) takes it to z.
    CHECK((rotation_xyz_degrees({90, 90, 0}) * Vec3::UnitY() - Vec3::UnitZ()).norm() > 1);
    // z-up to y-up: -90 degrees about x takes z to y and y to -z.
    CHECK((rotation_xyz_degrees({-90, 0, 0}) * Vec3::UnitZ() - Vec3::UnitY()).norm() < 1e-15);
    CHECK((rotation_xyz_degrees({-90, 0, 0}) * Vec3::UnitY() + Vec3::UnitZ()).norm() < 1e-15);
}

TEST_CASE("transform: scale, then rotation, then translation")
{
    Transform t;
    t.scale = {2, 3, 4};
    t.rotation = {0, 0, 90};
    t.translation = {10, 20, 30};
    CHECK_FALSE(t.is_identity());
    // (1, 1, 1) -> scaled (2, 3, 4) -> about z by 90 (-3, 2, 4) -> moved.
    CHECK((t.apply(Vec3(1, 1, 1)) - Vec3(7, 22, 34)).norm() < 1e-13);
    // The scale is along the mesh's own axes, before the rotation: rotating
    // first would scale (-1, 1, 1) into (-2, 3, 4), another point.
    const Vec3 rotated_first = t.scale.cwiseProduct(rotation_xyz_degrees(t.rotation) * Vec3(1, 1, 1)) + t.translation;
    CHECK((rotated_first - Vec3(8, 23, 34)).norm() < 1e-13);
    CHECK((t.apply(Vec3::Zero()) - t.translation).norm() == 0);
}
