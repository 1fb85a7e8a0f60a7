/// @file The registry of membrane force terms. Adding one: a header with a
/// struct that has add_forces(CellView), add_forces(CellView, TriangleSums &)
/// (its forces, with its triangle terms left to a shared pass), the same on a
/// CellBatch, uses_velocities() and energy(CellView), and its name in this
/// list; dispatch is std::visit, so nothing else changes.
#pragma once

#include "bonded_interactions/OifGlobalForces.hpp"
#include "bonded_interactions/OifLocalForces.hpp"

#include <algorithm>
#include <array>
#include <variant>
#include <vector>

namespace cellflow::bonded {

using BondedInteraction = std::variant<OifLocalForces, OifGlobalForces>;

inline void add_forces(BondedInteraction const &ia, CellView const &cell) {
  std::visit([&](auto const &term) { term.add_forces(cell); }, ia);
}

/// The forces of all @p terms (a cell type's) on one cell. Their triangle
/// terms (local area, global area, volume) share one pass over the triangles.
inline void add_forces(std::vector<BondedInteraction> const &terms, CellView const &cell) {
  TriangleSums triangles;
  for (auto const &ia : terms)
    std::visit([&](auto const &term) { term.add_forces(cell, triangles); }, ia);
  triangles.apply(cell);
}

/// The same on CellBatch::lanes cells of one type at once (bit for bit).
inline void add_forces(std::vector<BondedInteraction> const &terms, CellBatch const &batch) {
  std::array<TriangleSums, CellBatch::lanes> triangles;
  for (auto const &ia : terms)
    std::visit([&](auto const &term) { term.add_forces(batch, triangles.data()); }, ia);
  apply_triangle_sums(batch.nodes, triangles.data());
}

/// Whether a term of @p terms reads the nodes' velocities.
inline bool uses_velocities(std::vector<BondedInteraction> const &terms) {
  return std::any_of(terms.begin(), terms.end(), [](auto const &ia) {
    return std::visit([](auto const &term) { return term.uses_velocities(); }, ia);
  });
}

inline double energy(BondedInteraction const &ia, CellView const &cell) {
  return std::visit([&](auto const &term) { return term.energy(cell); }, ia);
}

} // namespace cellflow::bonded
