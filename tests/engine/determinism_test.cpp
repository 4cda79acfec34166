// Determinism: a run is a pure function of its inputs. Same binary, same machine: same bits (collision.md §3
// #13, Box2D's determinism test against a committed hash).
#include <gtest/gtest.h>

#include <bit>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <numbers>

#include "engine/engine.hpp"

namespace breakup::engine {
namespace {

// FNV-1a over the bit patterns of the doubles (order matters).
struct Fnv1a {
  std::uint64_t hash = 0xcbf29ce484222325ull;
  void add(double value) {
    const auto bits = std::bit_cast<std::uint64_t>(value);
    for (int byte = 0; byte < 8; ++byte) {
      hash ^= (bits >> (8 * byte)) & 0xffu;
      hash *= 0x100000001b3ull;
    }
  }
};

// The sphere of configs/examples/sphere.toml (aluminium, TITAN's table: physics.md §3.5) flown 60 s, tumbling
// off-axis so that attitude, rates, shadowing and the thermal model all move.
CaseSpec tumbling_sphere() {
  constexpr double deg = std::numbers::pi / 180.0;
  CaseSpec spec;
  spec.name = "determinism";
  ComponentSpec ball;
  ball.name = "ball";
  ball.mesh = make_sphere(1.0, 3);
  ball.density_kg_m3 = 200.0;
  ball.material.name = "aluminium";
  ball.material.cp_J_kgK_by_K = {{293.0, 877.5}, {906.15, 1131.6}};
  ball.material.emissivity_by_K = {{250.0, 0.105}, {360.0, 0.12}, {580.0, 0.14}, {800.0, 0.16}};
  ball.material.melt_temperature_K = 906.15;
  ball.material.latent_heat_J_kg = 361.5e3;
  spec.components.push_back(ball);
  spec.initial.altitude_m = 100e3;
  spec.initial.latitude_rad = -21.1286 * deg;
  spec.initial.longitude_rad = -174.0972 * deg;
  spec.initial.speed_m_s = 7500.0;
  spec.initial.flight_path_angle_rad = -1.5 * deg;
  spec.initial.heading_rad = 140.8619 * deg;
  spec.initial.omega_BI_B_rad_s = Vec3(3.0, 10.0, -2.0) * deg;
  spec.termination.altitude_m = 63e3;
  spec.termination.time_s = 60.0;
  spec.output.interval_s = 1.0;
  return spec;
}

std::uint64_t final_state_hash(const CaseSpec& spec, RunRecord* record_out = nullptr) {
  const Model model = build_model(spec);
  State state = initial_state(model);
  Workspace workspace(model);
  RunRecord record = run(model, state, workspace);
  Fnv1a fnv;
  fnv.add(state.t_s);
  for (const BodyState& body : state.bodies) {
    for (int i = 0; i < 3; ++i) fnv.add(body.r_BF_F_m[i]);
    for (int i = 0; i < 3; ++i) fnv.add(body.v_BF_F_m_s[i]);
    fnv.add(body.q_FB.w()), fnv.add(body.q_FB.x()), fnv.add(body.q_FB.y()), fnv.add(body.q_FB.z());
    for (int i = 0; i < 3; ++i) fnv.add(body.omega_BI_B_rad_s[i]);
    fnv.add(body.temperature_K);
    fnv.add(body.mass_kg);
  }
  // The sample fields of the motion, loads and heating (the energy budget's, which follow from them, are
  // pinned with every other run.h5 column by tests/regression/run_digests.txt).
  const std::size_t width = body_sample_width();
  const std::size_t motion_fields = body_sample_offset("energy_translation_J");
  for (const BodyTrack& track : record.bodies) {
    for (std::size_t row = 0; row < track.sample_count(); ++row) {
      for (std::size_t k = 0; k < motion_fields; ++k) fnv.add(track.rows[row * width + k]);
    }
  }
  if (record_out != nullptr) *record_out = std::move(record);
  return fnv.hash;
}

TEST(Determinism, TwoRunsOfTheSameModelAreBitIdentical) {
  RunRecord record;
  const std::uint64_t first = final_state_hash(tumbling_sphere(), &record);
  ASSERT_EQ(record.status, RunStatus::completed) << record.message;
  EXPECT_EQ(first, final_state_hash(tumbling_sphere()));
}

TEST(Determinism, FinalStateMatchesTheCommittedHash) {
  // Committed from this code on the project's machine kind (x86-64, Debian 12, g++ 12, -ffp-contract=off).
  // A change here means the numerics changed: if intended, say why in the commit and update the constant.
  // 0xe081dd561a87c899 before Dormand-Prince FSAL; the same code with FSAL switched off still gives it, and
  // the FSAL run agrees with it to ~1e-13 relative in every state component (127 steps either way).
  // 0xecb537c5e24826e7 before issue 25's VHS mixture mean free path became the default; 0x47da7e573c9c7574
  // before its four-lane panel kernel (CHANGELOG.md, 2026-12-24 evening).
  constexpr std::uint64_t kCommittedHash = 0x993380bfdc2669f5;
  const std::uint64_t hash = final_state_hash(tumbling_sphere());
  std::printf("final state hash: 0x%016" PRIx64 "\n", hash);
  EXPECT_EQ(hash, kCommittedHash);
}

TEST(Determinism, HardSphereMeanFreePathHasItsCommittedHash) {
  // The hard-sphere mean free path (the other gas-model keys at their defaults) has its own committed hash,
  // different from the default VHS mixture's. The sphere flies 60 s from 100 km with L_ref = 2 m, through
  // transitional pressure and heat flux (Kn 0.07 at the start), so the Knudsen number, both bridges and van
  // Driest are covered.
  CaseSpec spec = tumbling_sphere();
  spec.engine.aero.gas.mean_free_path = MeanFreePathModel::hard_sphere;
  const std::uint64_t hash = final_state_hash(spec);
  EXPECT_EQ(hash, 0x723f253818ea65e5);
  EXPECT_NE(hash, final_state_hash(tumbling_sphere()));
}

TEST(Determinism, PeerGasSettingsFlyAndAreDeterministic) {
  // docs/config.md's TITAN settings (issue 25): every body gets its heat-flux bridge end points when it is
  // built (Kn = the limits on its own reference length), the run completes, twice the same, and
  // differs from the default run.
  CaseSpec spec = tumbling_sphere();
  AeroSettings& aero = spec.engine.aero;
  aero.gas = {MeanFreePathModel::vhs_mixture, ViscosityModel::species_mixture};
  aero.heat_flux_bridge_ends = HeatFluxBridgeEnds::limit_altitude;
  aero.heat_flux_bridge_variable = HeatFluxBridgeVariable::knudsen;
  const Model model = build_model(spec);
  const HeatBridgeEnds& ends = model.bodies.front().heat_bridge_ends;
  const double length_m = model.bodies.front().reference_length_m;
  EXPECT_NEAR(ends.continuum.mean_free_path_m / (aero.knudsen_continuum_heat * length_m), 1.0, 1e-6);
  EXPECT_NEAR(ends.free_molecular.mean_free_path_m / (aero.knudsen_free_molecular * length_m), 1.0, 1e-6);
  RunRecord record;
  const std::uint64_t first = final_state_hash(spec, &record);
  ASSERT_EQ(record.status, RunStatus::completed) << record.message;
  EXPECT_EQ(first, final_state_hash(spec));
  EXPECT_NE(first, final_state_hash(tumbling_sphere()));
}

}  // namespace
}  // namespace breakup::engine
