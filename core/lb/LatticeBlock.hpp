/// @file The local block of lattice nodes with one ghost layer.
///
/// Each rank owns one block of the lattice (offset says where); on one rank
/// the block is the whole periodic box. LBFluid exchanges the ghost layer
/// with the neighbouring blocks (messages, or copies of its own images).
#pragma once

#include "utils/Vector.hpp"

#include <cstddef>

namespace cellflow::lb {

struct LatticeBlock {
  static constexpr int ghost = 1;

  LatticeBlock() = default;
  LatticeBlock(Vector3i const &interior, Vector3i const &global_offset)
      : n(interior), offset(global_offset), padded(interior.array() + 2 * ghost) {
    stride_y = padded[0];
    stride_z = static_cast<std::ptrdiff_t>(padded[0]) * padded[1];
    size = stride_z * padded[2];
  }

  Vector3i n = Vector3i::Zero();      ///< interior nodes per axis
  Vector3i offset = Vector3i::Zero(); ///< global index of the first interior node
  Vector3i padded = Vector3i::Zero(); ///< nodes per axis including ghosts
  std::ptrdiff_t stride_y = 0, stride_z = 0, size = 0;

  /// Linear index of padded coordinates (0 .. n+1 on each axis).
  std::ptrdiff_t index(int x, int y, int z) const { return x + stride_y * y + stride_z * z; }
  /// Linear index of a local interior node (0 .. n-1 on each axis).
  std::ptrdiff_t interior_index(Vector3i const &i) const {
    return index(i[0] + ghost, i[1] + ghost, i[2] + ghost);
  }
  std::ptrdiff_t interior_count() const { return static_cast<std::ptrdiff_t>(n[0]) * n[1] * n[2]; }
  /// Offset between a node and its neighbour along c.
  std::ptrdiff_t shift(int cx, int cy, int cz) const { return cx + stride_y * cy + stride_z * cz; }
};

} // namespace cellflow::lb
