/// @file A cell type (mesh, reference geometry, membrane force terms) and a
/// cell (one placed copy of a type: a contiguous range of particles).
#pragma once

#include "bonded_interactions/BondedInteraction.hpp"
#include "bonded_interactions/CellView.hpp"
#include "oif/Mesh.hpp"

#include <memory>
#include <vector>

namespace cellflow::oif {

class CellType {
public:
  /// The mesh's node positions are the relaxed shape of the membrane.
  CellType(Mesh mesh, std::vector<bonded::BondedInteraction> interactions)
      : m_mesh(std::move(mesh)), m_interactions(std::move(interactions)),
        m_reference(bonded::reference_geometry(m_mesh, m_mesh.nodes().data())) {}

  Mesh const &mesh() const { return m_mesh; }
  bonded::MeshReference const &reference() const { return m_reference; }
  std::vector<bonded::BondedInteraction> const &interactions() const { return m_interactions; }

private:
  Mesh m_mesh;
  std::vector<bonded::BondedInteraction> m_interactions;
  bonded::MeshReference m_reference;
};

struct Cell {
  std::shared_ptr<CellType const> type;
  int first_particle; ///< mesh node k is particle first_particle + k
};

} // namespace cellflow::oif
