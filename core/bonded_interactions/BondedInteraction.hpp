/// @file The registry of membrane force terms. Adding one: a header with a
/// struct that has add_forces(CellView) and energy(CellView), and its name in
/// this list; dispatch is std::visit, so nothing else changes.
#pragma once

#include "bonded_interactions/OifGlobalForces.hpp"
#include "bonded_interactions/OifLocalForces.hpp"

#include <variant>

namespace cellflow::bonded {

using BondedInteraction = std::variant<OifLocalForces, OifGlobalForces>;

inline void add_forces(BondedInteraction const &ia, CellView const &cell) {
  std::visit([&](auto const &term) { term.add_forces(cell); }, ia);
}

inline double energy(BondedInteraction const &ia, CellView const &cell) {
  return std::visit([&](auto const &term) { return term.energy(cell); }, ia);
}

} // namespace cellflow::bonded
