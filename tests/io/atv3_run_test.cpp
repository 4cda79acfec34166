// The ATV-3 case's REBR phase, short enough for every CI build (issue 4 §3-4): the nominal vehicle
// (configs/atv3/nominal.toml) with its entry-interface velocity, flight-path angle, heading, attitude and
// pitch rate, but entering at 71.5 km, so the run covers the REBR's release at 71.2 km, the cap's separation
// at 69.4 km and a few seconds with the bay open. The solar-array and propulsion-bay joints, whose triggers
// lie above the start, are moved below the end of the run: the whole vehicle hosts the REBR. Checked at every
// step: the REBR never crosses a wall of the payload bay (configs/atv3/README.md: the racks' aisle,
// x 1.728-6.512 m, |y|, |z| <= 1.15 m in the vehicle frame) and leaves it only through the front opening the
// cap leaves; while the cap is on, it is shadowed (zero drag, zero heat flux: a closed cavity blocks every
// ray, tests/engine shadow oracle). The run stops once the REBR is out in front of the bay, which leaves
// nothing to check. Whether and when it gets out is chaotic: with the 48-gon collision surfaces it left at
// 13.2 s; with the 16-gons (configs/atv3/README.md) it stays in to the 16 s limit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "engine/model.hpp"
#include "engine/record.hpp"
#include "engine/simulation.hpp"
#include "io/case_file.hpp"
#include "tests/support/support.hpp"

namespace breakup {
namespace {

using engine::Vec3;

constexpr double kStartAltitudeKm = 71.5;
constexpr double kBayFrontX_m = 1.728;  // the cap's aft face: the opening once the cap has gone
constexpr double kBayRearX_m = 6.512;   // the EEB's front face
constexpr double kBayHalfWidth_m = 1.15;
constexpr double kRoundOff_m = 1e-6;  // ECEF positions of ~6.4e6 m carry ~1e-9 m of rounding

bool holds(const engine::Model& model, const engine::BodyState& body, const std::string& component) {
  for (const std::size_t index : body.model->components) {
    if (model.components[index].name == component) return true;
  }
  return false;
}

engine::CaseSpec short_case() {
  const auto nominal = test::source_dir() / "configs/atv3/nominal.toml";
  std::vector<io::CaseOverride> overrides{{"initial.altitude_km", {kStartAltitudeKm}},
                                          {"termination.time_s", {16.0}}};
  for (const engine::JointSpec& joint : io::load_case(nominal).joints) {
    if (joint.trigger.quantity == engine::TriggerSpec::Quantity::altitude &&
        joint.trigger.value > kStartAltitudeKm * 1e3)
      overrides.push_back({"joint." + joint.name + ".trigger.altitude_km", {50.0}});
  }
  return io::load_case(nominal, overrides);
}

TEST(Atv3Run, RebrStaysInTheBayUntilItOpensAndLeavesOnlyThroughTheOpening) {
  const engine::Model model = engine::build_model(short_case());
  engine::State state = engine::initial_state(model);
  engine::Workspace workspace(model);
  engine::RunRecord record;
  workspace.sync(state);
  engine::record_sample(model, state, workspace, record);
  ++state.output_index;
  engine::fire_due_triggers(model, state, workspace, record);

  double released_s = -1.0, opened_s = -1.0, escaped_s = -1.0;
  double rebr_peak_deg_s = 0.0, host_peak_deg_s = 0.0, closest_wall_m = 1e9;
  std::size_t steps = 0, loaded_while_closed = 0;
  while (!state.finished) {
    ASSERT_NE(engine::step(model, state, workspace, record), engine::StepOutcome::failed) << record.message;
    ++steps;
    const engine::BodyState* host = nullptr;
    const engine::BodyState* rebr = nullptr;
    std::size_t rebr_index = 0;
    for (std::size_t i = 0; i < state.bodies.size(); ++i) {
      const engine::BodyState& body = state.bodies[i];
      if (!body.alive) continue;
      if (holds(model, body, "epm_walls")) host = &body;
      if (holds(model, body, "rebr") && !holds(model, body, "epm_walls")) {
        rebr = &body;
        rebr_index = i;
      }
    }
    ASSERT_NE(host, nullptr);
    if (rebr == nullptr) continue;  // still mounted
    if (released_s < 0.0) released_s = state.t_s;
    const bool closed = holds(model, *host, "epm_cap_rear_cone");
    if (!closed && opened_s < 0.0) opened_s = state.t_s;
    rebr_peak_deg_s = std::max(rebr_peak_deg_s, rebr->omega_BI_B_rad_s.norm() * 180.0 / M_PI);
    host_peak_deg_s = std::max(host_peak_deg_s, host->omega_BI_B_rad_s.norm() * 180.0 / M_PI);
    if (escaped_s >= 0.0) break;  // out through the opening: nothing left to check
    // Every REBR vertex in the host's vehicle frame.
    bool all_in_front = true;
    for (const Vec3& vertex_B : rebr->model->mesh_B.vertices_m) {
      const Vec3 x_F = rebr->r_BF_F_m + rebr->q_FB * vertex_B;
      const Vec3 x_V = host->q_FB.conjugate() * (x_F - host->r_BF_F_m) + host->model->com_in_vehicle_m;
      const double lateral = std::max(std::abs(x_V.y()), std::abs(x_V.z()));
      ASSERT_LE(x_V.x(), kBayRearX_m + kRoundOff_m) << "through the EEB face at t = " << state.t_s << " s";
      if (closed) {
        ASSERT_GE(x_V.x(), kBayFrontX_m - kRoundOff_m) << "through the cap at t = " << state.t_s << " s";
      }
      if (x_V.x() >= kBayFrontX_m) {
        ASSERT_LE(lateral, kBayHalfWidth_m + kRoundOff_m)
            << "through a rack at t = " << state.t_s << " s: vertex " << x_V.transpose() << " excess "
            << lateral - kBayHalfWidth_m;
        closest_wall_m = std::min({closest_wall_m, kBayHalfWidth_m - lateral, kBayRearX_m - x_V.x()});
      }
      all_in_front = all_in_front && x_V.x() < kBayFrontX_m;
    }
    if (all_in_front) escaped_s = state.t_s;
    if (closed) {
      const engine::BodyLoads loads = engine::body_loads(model, state, rebr_index, workspace);
      if (loads.force_F_N.norm() != 0.0 || loads.aero.heat_rate_W != 0.0) ++loaded_while_closed;
    }
  }
  const engine::CollisionCounters& collisions = state.counters.collisions;
  std::printf(
      "steps %zu, released %.3f s, cap off %.3f s, escaped %.3f s (-1: stayed), contacts %llu in %llu "
      "contact steps, max penetration %.3g m, closest approach to a wall %.3g m, peak |omega| REBR "
      "%.0f deg/s, host %.1f deg/s\n",
      steps, released_s, opened_s, escaped_s, static_cast<unsigned long long>(collisions.contacts),
      static_cast<unsigned long long>(collisions.contact_steps), collisions.max_penetration_m, closest_wall_m,
      rebr_peak_deg_s, host_peak_deg_s);
  if (escaped_s < 0.0) {
    EXPECT_EQ(record.status, engine::RunStatus::completed) << record.message;
  }
  EXPECT_GT(released_s, 0.0);
  EXPECT_GT(opened_s, released_s);
  EXPECT_GT(collisions.contacts, 0u);  // it really hit the walls: the containment checks were exercised
  EXPECT_EQ(loaded_while_closed, 0u);
}

}  // namespace
}  // namespace breakup
