/// @file Small fixed-size vector types used throughout the core.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry> // cross products

#include <array>
#include <cstddef>

namespace cellflow {

using Vector3d = Eigen::Vector3d;
using Vector3i = Eigen::Vector3i;

} // namespace cellflow
