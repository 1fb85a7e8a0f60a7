/// @file Point particles (membrane nodes) stored as a structure of arrays.
///
/// A particle's id is its index in the system's store. A rank's working
/// store during a run on several ranks (see Decomposition) holds a subset,
/// in increasing id, and their ids in `id`.
#pragma once

#include "utils/Vector.hpp"

#include <cstdint>
#include <vector>

namespace cellflow {

struct Particles {
  /// Adds one particle, returns its id.
  /// @throws std::invalid_argument for a non-positive mass or a negative type.
  int add(Vector3d const &pos, Vector3d const &vel, double mass, int type, int cell = -1);
  /// The checks of add() without adding (to validate a batch before adding any).
  static void validate(Vector3d const &pos, Vector3d const &vel, double mass, int type);

  int size() const { return static_cast<int>(pos.size()); }
  /// The id of the particle at index @p i (its index when `id` is empty).
  int id_of(int i) const { return id.empty() ? i : id[i]; }
  /// True when coordinate @p dim of particle @p i is held fixed (ESPResSo's fix).
  bool fixed(int i, int dim) const { return (fix[i] >> dim) & 1u; }
  /// Throws std::invalid_argument naming the parameter if @p id is not a particle.
  void check_id(int id, char const *what) const;

  std::vector<Vector3d> pos;       ///< position, not folded into the box
  std::vector<Vector3d> vel;       ///< velocity
  std::vector<Vector3d> force;     ///< total force of the last force calculation
  std::vector<Vector3d> ext_force; ///< constant external force
  std::vector<double> mass;
  std::vector<int> type;         ///< selects non-bonded interactions
  std::vector<int> cell;         ///< id of the cell the particle belongs to, -1 for none
  std::vector<std::uint8_t> fix; ///< bit k set: coordinate k is fixed
  std::vector<int> id;           ///< per particle its id, where not its index (else empty)
};

} // namespace cellflow
