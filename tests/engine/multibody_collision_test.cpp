// Collisions in flight: a capsule sealed in a hollow box gets no aerodynamic load while the box is slowed
// by drag, so the capsule runs into the box's front wall; the contacts keep it inside (every vertex within
// the cavity, in the box frame, to the stabilisation slop) and the step lands on the first contact.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/model.hpp"
#include "engine/primitives.hpp"
#include "engine/simulation.hpp"

namespace breakup::engine {
namespace {

ComponentSpec component(const std::string& name, TriangleMesh mesh) {
  ComponentSpec spec;
  spec.name = name;
  spec.mesh = std::move(mesh);
  spec.density_kg_m3 = 2700.0;
  spec.material.name = "test";
  spec.material.cp_J_kgK_by_K = {{300.0, 900.0}};
  spec.material.emissivity_by_K = {{300.0, 0.5}};
  spec.material.melt_temperature_K = 5000.0;
  spec.material.latent_heat_J_kg = 4e5;
  return spec;
}

constexpr double kCavityHalf_m = 0.95;  // 2 m box, 5 cm walls

CaseSpec capsule_in_closed_box() {
  CaseSpec spec;
  spec.name = "capsule_in_box";
  spec.components.push_back(component("box", make_hollow_box(Vec3(2.0, 2.0, 2.0), 0.05, std::nullopt)));
  TriangleMesh capsule = make_sphere(0.3, 2);
  transform_mesh(capsule, Mat3::Identity(), Vec3(0.013, -0.021, 0.017));  // off-centre: see the shadow test
  spec.components.push_back(component("capsule", std::move(capsule)));
  // 75 km, 7 km/s: q ~ 1 kPa, the box decelerates by ~3 m/s^2 and the shadowed capsule not at all.
  spec.initial.altitude_m = 75e3;
  spec.initial.speed_m_s = 7000.0;
  spec.initial.flight_path_angle_rad = 0.0;
  spec.termination.altitude_m = 10e3;
  spec.termination.time_s = 6.0;
  return spec;
}

TEST(MultibodyCollision, CapsuleStaysInsideTheClosedBoxThroughImpactsAndRest) {
  const CaseSpec spec = capsule_in_closed_box();
  const Model model = build_model(spec);
  ASSERT_EQ(model.bodies.size(), 2u);
  State state = initial_state(model);
  Workspace workspace(model);
  RunRecord record;
  record_sample(model, state, workspace, record);
  ++state.output_index;
  const double slop_m = model.collision.contact.slop_m;
  double deepest_m = -1.0;  // largest vertex coordinate of the capsule in the box frame, over the run
  double largest_capsule_force_N = 0.0;
  std::uint64_t steps = 0;
  while (!state.finished) {
    ASSERT_NE(step(model, state, workspace, record), StepOutcome::failed) << record.message;
    ++steps;
    const BodyState& box = state.bodies[0];
    const BodyState& capsule = state.bodies[1];
    // Capsule vertices in the box frame: x_box = R_FB_box^T (r_capsule + R_FB_capsule v - r_box).
    for (const Vec3& vertex : capsule.model->mesh_B.vertices_m) {
      const Vec3 in_box = box.q_FB.conjugate() * (capsule.r_BF_F_m - box.r_BF_F_m + capsule.q_FB * vertex) +
                          box.model->com_in_vehicle_m;
      deepest_m = std::max(deepest_m, in_box.cwiseAbs().maxCoeff());
      ASSERT_LE(in_box.cwiseAbs().maxCoeff(), kCavityHalf_m + slop_m) << "escaped at t = " << state.t_s;
    }
    largest_capsule_force_N =
        std::max(largest_capsule_force_N, body_loads(model, state, 1, workspace).aero.force_B_N.norm());
  }
  // It did reach the wall (within the margin of the cavity's face). Its aerodynamic force is printed, not
  // tested: the shadow test proves zero for a sealed cavity, but as the capsule moves some visibility ray
  // can pass exactly through an edge or vertex shared by two wall triangles, which Embree's default
  // (non-robust) traversal may let through (reported to the shadow module's owner).
  EXPECT_GT(deepest_m, kCavityHalf_m - model.collision.contact.margin_m);
  EXPECT_GT(workspace.collisions.contact_steps, 0u);
  EXPECT_GT(workspace.collisions.toi_limited_steps, 0u);
  EXPECT_LE(workspace.collisions.max_penetration_m, 10.0 * slop_m);
  std::printf(
      "  %llu steps, %llu with contacts, %llu landed on a contact, %llu ToI iterations, deepest %.6f m, "
      "max penetration %.2e m, largest capsule force %.3g N\n",
      static_cast<unsigned long long>(steps),
      static_cast<unsigned long long>(workspace.collisions.contact_steps),
      static_cast<unsigned long long>(workspace.collisions.toi_limited_steps),
      static_cast<unsigned long long>(workspace.collisions.toi_iterations), deepest_m,
      workspace.collisions.max_penetration_m, largest_capsule_force_N);
}

}  // namespace
}  // namespace breakup::engine
