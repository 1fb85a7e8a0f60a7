// Membrane force terms: force = -grad(energy) for the conservative terms,
// hand-computed values for the area terms, no net force or torque.
#include "bonded_interactions/BondedInteraction.hpp"
#include "mesh_fixtures.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

using namespace cellflow;
using namespace cellflow::bonded;

namespace {

/// A geodesic sphere as reference and a randomly deformed, moving copy of it.
struct Deformed {
  explicit Deformed(double amplitude, int levels = 2)
      : data(test::icosphere(levels, 4.)), mesh(data.nodes, data.triangles),
        reference(reference_geometry(mesh, mesh.nodes().data())) {
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> u(-1., 1.);
    for (auto const &x : mesh.nodes()) {
      pos.push_back(x * 1.05 + amplitude * Vector3d(u(rng), u(rng), u(rng)));
      vel.emplace_back(u(rng), u(rng), u(rng));
    }
    force.assign(pos.size(), Vector3d::Zero());
  }
  CellView view() { return {mesh, reference, pos.data(), vel.data(), force.data()}; }
  std::vector<Vector3d> forces(BondedInteraction const &ia) {
    std::fill(force.begin(), force.end(), Vector3d::Zero());
    add_forces(ia, view());
    return force;
  }

  test::MeshData data;
  oif::Mesh mesh;
  MeshReference reference;
  std::vector<Vector3d> pos, vel, force;
};

/// Largest deviation between the forces @p f and the central-difference
/// -grad of @p energy (of the cell's positions), relative to max |F|.
double gradient_error(Deformed &cell, std::vector<Vector3d> const &f,
                      std::function<double()> const &energy) {
  double const h = 1e-6;
  double fmax = 0., err = 0.;
  for (std::size_t i = 0; i < cell.pos.size(); ++i)
    for (int d = 0; d < 3; ++d) {
      double const x0 = cell.pos[i][d];
      cell.pos[i][d] = x0 + h;
      double const ep = energy();
      cell.pos[i][d] = x0 - h;
      double const em = energy();
      cell.pos[i][d] = x0;
      err = std::max(err, std::abs(f[i][d] + (ep - em) / (2. * h)));
      fmax = std::max(fmax, std::abs(f[i][d]));
    }
  EXPECT_GT(fmax, 1e-3) << "the test needs non-zero forces";
  return err / fmax;
}

double gradient_error(Deformed &cell, BondedInteraction const &ia) {
  return gradient_error(cell, cell.forces(ia), [&] { return energy(ia, cell.view()); });
}

void expect_no_net_force_or_torque(Deformed &cell, BondedInteraction const &ia) {
  auto const f = cell.forces(ia);
  Vector3d total = Vector3d::Zero(), torque = Vector3d::Zero();
  double fsum = 0.;
  for (std::size_t i = 0; i < f.size(); ++i) {
    total += f[i];
    torque += cell.pos[i].cross(f[i]);
    fsum += f[i].norm();
  }
  ASSERT_GT(fsum, 1e-3);
  // round-off of sums of O(fsum) terms; lever arm ~ 4
  EXPECT_LT(total.norm(), 1e-12 * fsum);
  EXPECT_LT(torque.norm(), 4e-12 * fsum);
}

} // namespace

TEST(OifLocalForces, RejectsBadModuli) {
  EXPECT_THROW(OifLocalForces(-1., 0., 0., 0., 0.), std::invalid_argument);
  EXPECT_THROW(OifLocalForces(1., 1., 0., 0., 0.), std::invalid_argument);
  EXPECT_THROW(OifLocalForces(0., 0., std::nan(""), 0., 0.), std::invalid_argument);
  EXPECT_THROW(OifGlobalForces(0., -1.), std::invalid_argument);
}

TEST(OifLocalForces, NeoHookeanFactor) {
  EXPECT_DOUBLE_EQ(OifLocalForces::neo_hookean_kappa(1.), 1.);
  // (sqrt(2) + 2^-2.5) / (2 + 1/8)
  EXPECT_NEAR(OifLocalForces::neo_hookean_kappa(2.), (std::sqrt(2.) + std::pow(2., -2.5)) / 2.125,
              1e-15);
  // small strains: E ~ (lambda-1)^2/2
  EXPECT_NEAR(OifLocalForces::neo_hookean_energy(1.01), 0.5e-4, 1e-6);
}

TEST(OifLocalForces, ReferenceShapeHasNoForces) {
  Deformed cell(0.);
  cell.pos = cell.mesh.nodes();
  for (auto const &ia : {BondedInteraction(OifLocalForces(1., 0., 0.5, 0.2, 0.)),
                         BondedInteraction(OifGlobalForces(5., 10.))}) {
    auto const f = cell.forces(ia);
    for (auto const &fi : f)
      EXPECT_LT(fi.norm(), 1e-12);
  }
}

// Central differences with h = 1e-6: truncation ~h^2 |E'''| ~ 1e-12, round-off
// ~ 1e-16 E / h ~ 1e-9 relative; 1e-6 leaves room and still catches a wrong
// sign, factor or missing term (those give O(1) errors).
TEST(OifLocalForces, StretchingIsMinusGradient) {
  Deformed cell(0.15);
  EXPECT_LT(gradient_error(cell, OifLocalForces(1., 0., 0., 0., 0.)), 1e-6);
  EXPECT_LT(gradient_error(cell, OifLocalForces(0., 0.7, 0., 0., 0.)), 1e-6);
}

TEST(OifLocalForces, BendingIsMinusGradient) {
  Deformed cell(0.15);
  EXPECT_LT(gradient_error(cell, OifLocalForces(0., 0., 0.5, 0., 0.)), 1e-6);
}

TEST(OifGlobalForces, VolumeIsMinusGradient) {
  Deformed cell(0.15);
  EXPECT_LT(gradient_error(cell, OifGlobalForces(0., 10.)), 1e-6);
}

// The gradient form of the area terms is the gradient of its energy; ESPResSo's
// form, the control, is not (the difference is O(1), far above 1e-6).
TEST(OifAreaForces, GradientFormIsMinusGradient) {
  Deformed cell(0.15);
  auto const gradient = AreaForces::gradient;
  EXPECT_LT(gradient_error(cell, OifLocalForces(0., 0., 0., 0.2, 0., gradient)), 1e-6);
  EXPECT_LT(gradient_error(cell, OifGlobalForces(5., 0., gradient)), 1e-6);
  EXPECT_GT(gradient_error(cell, OifLocalForces(0., 0., 0., 0.2, 0.)), 1e-2);
  EXPECT_GT(gradient_error(cell, OifGlobalForces(5., 0.)), 1e-2);
}

TEST(OifForces, NoNetForceOrTorque) {
  Deformed cell(0.3);
  expect_no_net_force_or_torque(cell, OifLocalForces(1., 0., 0., 0., 0.));
  expect_no_net_force_or_torque(cell, OifLocalForces(0., 0., 0.5, 0., 0.));
  expect_no_net_force_or_torque(cell, OifLocalForces(0., 0., 0., 0.2, 0.));
  expect_no_net_force_or_torque(cell, OifLocalForces(0., 0., 0., 0., 1.5));
  expect_no_net_force_or_torque(cell, OifGlobalForces(5., 0.));
  expect_no_net_force_or_torque(cell, OifGlobalForces(0., 10.));
  expect_no_net_force_or_torque(cell, OifLocalForces(0., 0., 0., 0.2, 0., AreaForces::gradient));
  expect_no_net_force_or_torque(cell, OifGlobalForces(5., 0., AreaForces::gradient));
}

// Regular tetrahedron of edge s0 inflated to edge s: by symmetry each node gets
// a radial force. Local area: sum over its 3 faces of kal (A - A0) m / sum|m|^2
// with A = sqrt(3)/4 s^2, |m| = s/sqrt(3), sum of the three m = -8/3 P and
// |P| = s sqrt(3/8): |F| = kal (s^2 - s0^2) / (sqrt(2) s), pointing inward.
// Global area: |F| = kag s (s^2 - s0^2) / (sqrt(2) s0^2).
// The gradient form: on an equilateral face dA/dP is s/2 along -m. Local area:
// (kal/2) ((A - A0)/A0) (s/2) per face, ESPResSo's times A/A0 = (s/s0)^2, so
// the two agree to first order in the strain. Global area: (kag/2) ((S -
// S0)/S0) (s/2) per face, exactly ESPResSo's kag A_t ((S - S0)/S0) |m|/sum|m|^2
// = kag ((S - S0)/S0) s/4.
TEST(OifAreaForces, TetrahedronByHand) {
  double const s0 = 1., s = 1.2, kal = 0.3, kag = 2.;
  auto const ref = test::tetrahedron(s0);
  oif::Mesh const mesh(ref.nodes, ref.triangles);
  auto const reference = reference_geometry(mesh, mesh.nodes().data());
  auto pos = test::tetrahedron(s).nodes;
  std::vector<Vector3d> vel(4, Vector3d::Zero()), force(4, Vector3d::Zero());
  CellView const view{mesh, reference, pos.data(), vel.data(), force.data()};
  auto expect_radial = [&](double magnitude) {
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(force[i].norm(), magnitude, 1e-14);
      EXPECT_NEAR(force[i].normalized().dot(pos[i].normalized()), -1., 1e-14);
    }
    std::fill(force.begin(), force.end(), Vector3d::Zero());
  };
  for (auto form : {AreaForces::espresso, AreaForces::gradient}) {
    double const local_ratio = form == AreaForces::gradient ? s * s / (s0 * s0) : 1.;
    OifLocalForces(0., 0., 0., kal, 0., form).add_forces(view);
    expect_radial(local_ratio * kal * (s * s - s0 * s0) / (std::sqrt(2.) * s));
    OifGlobalForces(kag, 0., form).add_forces(view);
    expect_radial(kag * s * (s * s - s0 * s0) / (std::sqrt(2.) * s0 * s0));
  }
}

// The area forces are not gradients, but they must drive the area back: the
// rate of change of the area under the force direction, sum F . dA/dx, has the
// sign of A0 - A (checked for an inflated and a deflated deformed sphere).
TEST(OifAreaForces, RestoreTheArea) {
  for (double scale : {1.1, 0.9}) {
    Deformed cell(0.05);
    for (auto &x : cell.pos)
      x *= scale / 1.05;
    double const s = surface_volume(cell.view()).surface;
    double const ds = s - cell.reference.surface;
    ASSERT_GT(std::abs(ds), 0.01 * s);
    for (auto const &ia : {BondedInteraction(OifLocalForces(0., 0., 0., 0.2, 0.)),
                           BondedInteraction(OifGlobalForces(5., 0.))}) {
      auto const f = cell.forces(ia);
      // dS along the force direction, by a small step x -> x + eps F
      double const eps = 1e-6;
      auto pos = cell.pos;
      for (std::size_t i = 0; i < pos.size(); ++i)
        cell.pos[i] += eps * f[i];
      double const s_after = surface_volume(cell.view()).surface;
      cell.pos = pos;
      EXPECT_LT((s_after - s) * ds, 0.) << "scale " << scale;
    }
  }
}

TEST(OifLocalForces, MembraneViscosityDampsRelativeMotion) {
  // two nodes moving apart along their edge feel forces that pull them together
  Deformed cell(0.);
  cell.pos = cell.mesh.nodes();
  std::fill(cell.vel.begin(), cell.vel.end(), Vector3d::Zero());
  auto const &e = cell.mesh.edges()[0];
  Vector3d const bc = cell.pos[e.b] - cell.pos[e.c];
  cell.vel[e.b] = 0.5 * bc;
  auto const f = cell.forces(OifLocalForces(0., 0., 0., 0., 2.));
  // c and its other neighbours are at rest, so c only feels edge b-c:
  // F_c = -kvisc [(b-c).(v_c - v_b)/|b-c|^2] (b-c) = +2 * 0.5 (b - c)
  EXPECT_LT((f[e.c] - 1.0 * bc).norm(), 1e-14);
  // b is pulled back by all its edges
  EXPECT_LT(f[e.b].dot(cell.vel[e.b]), 0.);
}

// A cell type's terms share one pass over the triangles (TriangleSums). With
// the gradient form every term is conservative: the shared forces must be
// -grad of the summed energy (central differences, h = 1e-6: error ~1e-9, as
// in the tests above). With ESPResSo's form, and for a type that mixes the
// forms (two passes), they must be the sum of the terms' own forces to
// round-off (the shared pass adds the coefficients before it multiplies);
// each term's own forces are checked by hand in TetrahedronByHand.
TEST(BondedInteractions, SharedTrianglePassIsTheSumOfTheTerms) {
  using Form = AreaForces;
  auto const forces = [](Deformed &cell, std::vector<BondedInteraction> const &terms) {
    std::fill(cell.force.begin(), cell.force.end(), Vector3d::Zero());
    add_forces(terms, cell.view());
    return cell.force;
  };
  {
    Deformed cell(0.05);
    std::vector<BondedInteraction> const terms{
        OifLocalForces(1.0, 0., 0.3, 0.7, 0., Form::gradient),
        OifGlobalForces(2.0, 5.0, Form::gradient)};
    auto const total_energy = [&] {
      double e = 0.;
      for (auto const &ia : terms)
        e += energy(ia, cell.view());
      return e;
    };
    EXPECT_LT(gradient_error(cell, forces(cell, terms), total_energy), 1e-6);
  }
  for (auto [local_form, global_form] :
       {std::pair{Form::espresso, Form::espresso}, std::pair{Form::espresso, Form::gradient}}) {
    Deformed cell(0.05);
    std::vector<BondedInteraction> const terms{OifLocalForces(1.0, 0., 0.3, 0.7, 0.2, local_form),
                                               OifGlobalForces(2.0, 5.0, global_form)};
    std::vector<Vector3d> separate(cell.pos.size(), Vector3d::Zero());
    for (auto const &ia : terms) {
      auto const f = cell.forces(ia);
      for (std::size_t i = 0; i < f.size(); ++i)
        separate[i] += f[i];
    }
    auto const shared = forces(cell, terms);
    double fmax = 0., err = 0.;
    for (std::size_t i = 0; i < separate.size(); ++i) {
      fmax = std::max(fmax, separate[i].cwiseAbs().maxCoeff());
      err = std::max(err, (shared[i] - separate[i]).cwiseAbs().maxCoeff());
    }
    ASSERT_GT(fmax, 1e-3) << "the test needs non-zero forces";
    EXPECT_LT(err, 1e-13 * fmax) << "forms " << static_cast<int>(local_form) << ", "
                                 << static_cast<int>(global_form);
  }
}
