#pragma once
// Basic types shared by the DEM: 3-vectors in the dimensionless units of docs/design.md §2
// (L0 = 1 mm, U0 = 10 m/s, T0 = 1e-4 s, M0 = 1e-9 kg).
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products

namespace agglo::dem {

using Vec3 = Eigen::Vector3d;

}  // namespace agglo::dem
