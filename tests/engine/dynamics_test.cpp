// 6-DoF flight over the rotating Earth: frames, conservation laws, Kepler, and an independent 3-DoF check.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "engine/engine.hpp"
#include "tests/engine/test_components.hpp"

namespace breakup::engine {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kRadPerDeg = kPi / 180.0;

// A 1 m aluminium-like sphere whose aerodynamics is a point mass with the given Cd (0: no aerodynamic force).
CaseSpec point_mass_case(double cd, const TriangleMesh& mesh) {
  CaseSpec spec;
  spec.name = "test";
  ComponentSpec component;
  component.name = "body";
  component.mesh = mesh;
  component.density_kg_m3 = 2700.0;
  component.material.name = "test";
  component.material.cp_J_kgK_by_K = {{300.0, 900.0}};
  component.material.emissivity_by_K = {{300.0, 0.5}};
  component.material.melt_temperature_K = 900.0;
  component.material.latent_heat_J_kg = 4e5;
  spec.components.push_back(component);
  spec.engine.point_mass = PointMassAero{.reference_area_m2 = kPi, .cd = cd, .cd_table = {}};
  spec.engine.aero.heat_flux_model = HeatFluxModel::sutton_graves;
  spec.initial.altitude_m = 500e3;
  spec.termination.altitude_m = 0.0;
  return spec;
}

Vec3 inertial_from_ecef(const Vec3& v_F, double t_s, double earth_rate) {
  // I and F coincide at t = 0; F turns about z at the Earth rate.
  return Eigen::AngleAxisd(earth_rate * t_s, Vec3::UnitZ()) * v_F;
}

TEST(Frames, GeodeticRoundTripIsBelowAMicrometre) {
  // GeographicLib's closed-form inverse; WGS-84 round trip accuracy is far below 1e-6 m.
  for (double lat = -89.5; lat <= 89.5; lat += 7.3) {
    for (double lon = -179.0; lon <= 180.0; lon += 23.7) {
      for (double h : {-100.0, 0.0, 63e3, 129.3638e3, 1000e3}) {
        const Geodetic point{lat * kRadPerDeg, lon * kRadPerDeg, h};
        const Geodetic back = ecef_to_geodetic(geodetic_to_ecef(point));
        EXPECT_LT((geodetic_to_ecef(back) - geodetic_to_ecef(point)).norm(), 1e-6);
        EXPECT_NEAR(back.height_m, h, 1e-6);
      }
    }
  }
}

TEST(Frames, WgsAxesAndNedBasis) {
  // WGS-84: a = 6378137 m on the equator, b = 6356752.314245 m at the pole (physics.md §4.1).
  EXPECT_NEAR(geodetic_to_ecef({0.0, 0.0, 0.0}).x(), 6378137.0, 1e-6);
  EXPECT_NEAR(geodetic_to_ecef({kPi / 2, 0.0, 0.0}).z(), 6356752.314245, 1e-5);
  // At (0, 0): north = +z, east = +y, down = -x.
  const Mat3 R_FN = rotation_FN(0.0, 0.0);
  EXPECT_TRUE(R_FN.col(0).isApprox(Vec3::UnitZ(), 1e-15));
  EXPECT_TRUE(R_FN.col(1).isApprox(Vec3::UnitY(), 1e-15));
  EXPECT_TRUE(R_FN.col(2).isApprox(-Vec3::UnitX(), 1e-15));
  EXPECT_NEAR((R_FN.transpose() * R_FN - Mat3::Identity()).norm(), 0.0, 1e-15);
}

TEST(Gravity, PointMassAndJ2MatchTheClosedForms) {
  EnvironmentSpec environment;
  const Vec3 r(7000e3, 0.0, 0.0);
  EXPECT_NEAR(gravity_F(r, environment).x(), -3.986004418e14 / (7000e3 * 7000e3), 1e-12);
  environment.gravity = EnvironmentSpec::Gravity::j2;
  // On the equator the J2 term adds a factor 1 + 1.5 J2 (Re/r)^2 (physics.md §4.1, z = 0).
  const double factor = 1.0 + 1.5 * 1.08262668e-3 * std::pow(6378137.0 / 7000e3, 2);
  EXPECT_NEAR(gravity_F(r, environment).x(), -3.986004418e14 / (7000e3 * 7000e3) * factor, 1e-12);
  // Over the pole: factor 1 + k (3 - 5) = 1 - 2 k.
  const Vec3 polar(0.0, 0.0, 7000e3);
  const double polar_factor = 1.0 - 3.0 * 1.08262668e-3 * std::pow(6378137.0 / 7000e3, 2);
  EXPECT_NEAR(gravity_F(polar, environment).z(), -3.986004418e14 / (7000e3 * 7000e3) * polar_factor, 1e-12);
}

TEST(Dynamics, TorqueFreeAsymmetricBodyConservesEnergyAndAngularMomentum) {
  // Euler's equations without torque conserve kinetic energy and the inertial angular momentum vector.
  // An asymmetric box (principal moments all different) spinning near its intermediate axis tumbles.
  CaseSpec spec = point_mass_case(0.0, make_box(Vec3(3.0, 2.0, 1.0)));
  spec.initial.omega_BI_B_rad_s = Vec3(0.05, 1.0, 0.05);
  spec.engine.integrator = Integrator::rk4;
  spec.engine.dt_s = 1e-3;
  spec.termination.time_s = 10.0;  // 10^4 steps
  spec.output.interval_s = 10.0;
  const Model model = build_model(spec);
  State state = initial_state(model);
  Workspace workspace(model);

  const Mat3& I = model.bodies[0].inertia_B_kg_m2;
  auto energy = [&](const BodyState& b) { return 0.5 * b.omega_BI_B_rad_s.dot(I * b.omega_BI_B_rad_s); };
  auto momentum_I = [&](const BodyState& b, double t) {
    return inertial_from_ecef(b.q_FB * (I * b.omega_BI_B_rad_s), t, model.environment.earth_rate_rad_s);
  };
  const double energy0 = energy(state.bodies[0]);
  const Vec3 momentum0 = momentum_I(state.bodies[0], 0.0);
  const RunRecord record = run(model, state, workspace);
  ASSERT_EQ(record.status, RunStatus::completed) << record.message;
  EXPECT_EQ(record.counters.steps_accepted, 10000u);
  EXPECT_NEAR(state.t_s, 10.0, 0.0);
  EXPECT_NEAR(energy(state.bodies[0]) / energy0 - 1.0, 0.0, 1e-9);
  EXPECT_LT((momentum_I(state.bodies[0], state.t_s) - momentum0).norm() / momentum0.norm(), 1e-9);
  // It did tumble: the body-axis rate changed a lot.
  EXPECT_GT((state.bodies[0].omega_BI_B_rad_s - spec.initial.omega_BI_B_rad_s).norm(), 0.1);
  // Its energy budget (EnergyBudget): no source acts on the rotation, and the rotational energy is what it
  // was created with, to the integrator's 1e-9.
  const EnergyBudget& budget = state.bodies[0].budget;
  EXPECT_EQ(budget.aero_moment_J, 0.0);
  EXPECT_EQ(budget.rotation.held_J, 0.0);
  EXPECT_EQ(budget.rotation.contacts_J, 0.0);
  EXPECT_EQ(budget.rotation.created_J, energy0);
  EXPECT_NEAR(kinetic_energy(state.bodies[0]).rotation_J / budget.explained_rotation_J() - 1.0, 0.0, 1e-9);
  // Its angular-momentum budget (AngularMomentumBudget): no source either, the engine's H_I is the one
  // computed here, and it is what the body was created with, to the integrator's 1e-9.
  const AngularMomentumBudget& momentum = state.bodies[0].momentum_budget;
  EXPECT_EQ(momentum.aero_I_N_m_s, Vec3::Zero());
  EXPECT_EQ(momentum.held_I_N_m_s, Vec3::Zero());
  EXPECT_EQ(momentum.contacts_I_N_m_s, Vec3::Zero());
  EXPECT_EQ(momentum.mass_loss_I_N_m_s, Vec3::Zero());
  EXPECT_LT((momentum.created_I_N_m_s - momentum0).norm(), 1e-15 * momentum0.norm());
  const Vec3 engine_momentum_I =
      angular_momentum_I(state.bodies[0], rotation_IF(model.environment.earth_rate_rad_s, state.t_s));
  EXPECT_LT((engine_momentum_I - momentum_I(state.bodies[0], state.t_s)).norm(), 1e-13 * momentum0.norm());
  EXPECT_LT((engine_momentum_I - momentum.explained_I_N_m_s()).norm(), 1e-9 * momentum0.norm());
}

TEST(Dynamics, AnAerodynamicMomentHeldConstantChangesTheAngularMomentumByMomentTimesTime) {
  // Euler's law dH_I/dt = M_I about the centre of mass: under a moment that stays constant, H_I(t) - H_I(0) =
  // M_I t, and so does the momentum budget's aerodynamic angular impulse. A blunted cone flies at 30 deg
  // incidence, 80 km, 7 km/s, at rest in rotation, so heavy (1e7 kg/m^3) that in 0.1 s it turns by ~1e-8
  // rad and slows by ~1e-6 m/s. Its moment then stays that of t = 0 but for the turn of the flow, (g / v) t ~
  // 1.4e-4 rad at 30 deg incidence, which moves this small moment (9.5 N m, its centre of pressure near the
  // centre of mass) by ~3e-4 of itself (1.45e-3 over 0.5 s: linear in t, as that cause is).
  CaseSpec spec;
  spec.name = "held_moment";
  spec.components.push_back(
      test_component("cone", make_sphere_cone(0.3, 1.0, 20.0 * kRadPerDeg, 24), Vec3::Zero(), 1e7));
  spec.initial.altitude_m = 80e3;
  spec.initial.speed_m_s = 7000.0;
  spec.initial.flight_path_angle_rad = 0.0;
  const double half_pitch = 0.5 * 30.0 * kRadPerDeg;
  spec.initial.q_NB_wxyz = {std::cos(half_pitch), 0.0, std::sin(half_pitch), 0.0};
  spec.termination.altitude_m = 10e3;
  spec.termination.time_s = 0.1;
  spec.output.interval_s = 0.1;
  const Model model = build_model(spec);
  State state = initial_state(model);
  Workspace workspace(model);
  const BodyLoads loads0 = body_loads(model, state, 0, workspace);
  const Vec3 moment0_I = state.bodies[0].q_FB * loads0.aero.moment_B_Nm;  // I = F at t = 0
  const Vec3 momentum0_I = angular_momentum_I(state.bodies[0], Quat::Identity());
  ASSERT_GT(moment0_I.norm(), 1.0);  // [N m] a real moment (9.5 N m)
  const RunRecord record = run(model, state, workspace);
  ASSERT_EQ(record.status, RunStatus::completed) << record.message;
  ASSERT_EQ(state.t_s, 0.1);
  const Vec3 expected_I = moment0_I * state.t_s;
  const Vec3 momentum_I =
      angular_momentum_I(state.bodies[0], rotation_IF(model.environment.earth_rate_rad_s, state.t_s));
  EXPECT_LT((momentum_I - momentum0_I - expected_I).norm(), 1e-3 * expected_I.norm());
  EXPECT_LT((state.bodies[0].momentum_budget.aero_I_N_m_s - expected_I).norm(), 1e-3 * expected_I.norm());
  std::printf("  M t = %.6e N m s; H - H0 off by %.2e, budget off by %.2e of it\n", expected_I.norm(),
              (momentum_I - momentum0_I - expected_I).norm() / expected_I.norm(),
              (state.bodies[0].momentum_budget.aero_I_N_m_s - expected_I).norm() / expected_I.norm());
}

TEST(Dynamics, DragFreeKeplerOrbitKeepsEnergyAndPeriod) {
  // Two-body problem: specific energy v^2/2 - mu/r is constant and the period is 2 pi sqrt(a^3/mu).
  CaseSpec spec = point_mass_case(0.0, make_sphere(1.0, 2));
  spec.initial.altitude_m = 500e3;
  spec.initial.latitude_rad = 10.0 * kRadPerDeg;
  spec.initial.speed_m_s = 7400.0;  // Earth-relative; inertial speed differs by omega x r
  spec.initial.flight_path_angle_rad = 0.5 * kRadPerDeg;
  spec.initial.heading_rad = 60.0 * kRadPerDeg;
  spec.engine.rtol = 1e-11;
  spec.engine.atol = 1e-9;
  spec.engine.dt_max_s = 20.0;
  spec.output.interval_s = 1e4;
  const double mu = spec.environment.mu_m3_s2;
  const double omega_E = spec.environment.earth_rate_rad_s;

  Model model = build_model(spec);
  State state = initial_state(model);
  const Vec3 r0 = state.bodies[0].r_BF_F_m;
  const Vec3 v0_I = state.bodies[0].v_BF_F_m_s + Vec3(0, 0, omega_E).cross(r0);
  const double energy0 = 0.5 * v0_I.squaredNorm() - mu / r0.norm();
  const double a = -mu / (2.0 * energy0);
  const double period = 2.0 * kPi * std::sqrt(a * a * a / mu);
  model.termination.time_s = period;
  model.output.interval_s = period;
  Workspace workspace(model);
  const RunRecord record = run(model, state, workspace);
  ASSERT_EQ(record.status, RunStatus::completed) << record.message;
  ASSERT_DOUBLE_EQ(state.t_s, period);

  const BodyState& end = state.bodies[0];
  const Vec3 v_I = end.v_BF_F_m_s + Vec3(0, 0, omega_E).cross(end.r_BF_F_m);
  const double energy = 0.5 * v_I.squaredNorm() - mu / end.r_BF_F_m.norm();
  EXPECT_NEAR(energy / energy0 - 1.0, 0.0, 1e-6);
  // After one period the inertial position is back where it started.
  const Vec3 r_I = inertial_from_ecef(end.r_BF_F_m, state.t_s, omega_E);
  EXPECT_LT((r_I - r0).norm() / r0.norm(), 1e-6);
}

// Independent 3-DoF point-mass integration in spherical coordinates over a rotating spherical-gravity Earth
// (physics.md §4.5, the classical Vinh form), drag only (no lift or side force).
struct ThreeDofState {
  double r, lon, lat, V, gamma, chi;  // geocentric radius, longitude, latitude; Earth-relative speed, angles
};

ThreeDofState three_dof_rates(const ThreeDofState& s, double drag_per_mass, double mu, double w) {
  const double g = mu / (s.r * s.r);
  const double cg = std::cos(s.gamma), sg = std::sin(s.gamma), cc = std::cos(s.chi), sc = std::sin(s.chi);
  const double cp = std::cos(s.lat), sp = std::sin(s.lat);
  ThreeDofState d;
  d.r = s.V * sg;
  d.lat = s.V * cg * cc / s.r;
  d.lon = s.V * cg * sc / (s.r * cp);
  d.V = -drag_per_mass - g * sg + w * w * s.r * cp * (cp * sg - sp * cg * cc);
  d.gamma =
      -g * cg / s.V + s.V * cg / s.r + 2.0 * w * cp * sc + w * w * s.r * cp * (cp * cg + sp * sg * cc) / s.V;
  d.chi = s.V * cg * sc * std::tan(s.lat) / s.r + w * w * s.r * sp * cp * sc / (s.V * cg) +
          2.0 * w * (sp - std::tan(s.gamma) * cc * cp);
  return d;
}

Vec3 three_dof_position(const ThreeDofState& s) {
  return s.r * Vec3(std::cos(s.lat) * std::cos(s.lon), std::cos(s.lat) * std::sin(s.lon), std::sin(s.lat));
}

TEST(Dynamics, BallisticEntryAgreesWithIndependentThreeDof) {
  // The study's entry state (physics.md §0 item 3: Earth-relative velocity), a ballistic sphere, 365 s.
  const TriangleMesh sphere = make_sphere(0.5, 2);
  CaseSpec spec = point_mass_case(0.92, sphere);
  spec.components[0].density_kg_m3 = 100.0;  // ballistic coefficient m/(Cd A) about 70 kg/m^2, like the REBR
  spec.engine.point_mass->reference_area_m2 = kPi * 0.25;
  spec.initial.altitude_m = 129.3638e3;
  spec.initial.latitude_rad = -21.1286 * kRadPerDeg;
  spec.initial.longitude_rad = -174.0972 * kRadPerDeg;
  spec.initial.speed_m_s = 7564.3;
  spec.initial.flight_path_angle_rad = -1.4678 * kRadPerDeg;
  spec.initial.heading_rad = 140.8619 * kRadPerDeg;
  spec.termination.time_s = 365.0;
  spec.output.interval_s = 365.0;
  spec.engine.rtol = 1e-10;
  spec.engine.atol = 1e-8;
  const Model model = build_model(spec);
  State state = initial_state(model);
  const double mass = model.bodies[0].mass_kg;
  const double cd_area = 0.92 * kPi * 0.25;

  // The 3-DoF starts from the same ECEF state, expressed in geocentric local-horizontal coordinates.
  const Vec3 r = state.bodies[0].r_BF_F_m, v = state.bodies[0].v_BF_F_m_s;
  ThreeDofState s;
  s.r = r.norm();
  s.lat = std::asin(r.z() / s.r);
  s.lon = std::atan2(r.y(), r.x());
  const Vec3 up = r / s.r;
  const Vec3 east = Vec3::UnitZ().cross(up).normalized();
  const Vec3 north = up.cross(east);
  s.V = v.norm();
  s.gamma = std::asin(v.dot(up) / s.V);
  s.chi = std::atan2(v.dot(east), v.dot(north));

  // Classical RK4 at 0.01 s; density at the geodetic altitude of the same point (same atmosphere).
  const double mu = spec.environment.mu_m3_s2, w = spec.environment.earth_rate_rad_s, dt = 0.01;
  auto rates = [&](const ThreeDofState& x) {
    const double h = ecef_to_geodetic(three_dof_position(x)).height_m;
    const double rho = model.atmosphere.at(h).density_kg_m3;
    return three_dof_rates(x, 0.5 * rho * x.V * x.V * cd_area / mass, mu, w);
  };
  auto axpy = [](const ThreeDofState& x, double a, const ThreeDofState& k) {
    return ThreeDofState{x.r + a * k.r, x.lon + a * k.lon,     x.lat + a * k.lat,
                         x.V + a * k.V, x.gamma + a * k.gamma, x.chi + a * k.chi};
  };
  for (int n = 0; n < 36500; ++n) {
    const ThreeDofState k1 = rates(s), k2 = rates(axpy(s, dt / 2, k1)), k3 = rates(axpy(s, dt / 2, k2)),
                        k4 = rates(axpy(s, dt, k3));
    s = ThreeDofState{s.r + dt / 6 * (k1.r + 2 * k2.r + 2 * k3.r + k4.r),
                      s.lon + dt / 6 * (k1.lon + 2 * k2.lon + 2 * k3.lon + k4.lon),
                      s.lat + dt / 6 * (k1.lat + 2 * k2.lat + 2 * k3.lat + k4.lat),
                      s.V + dt / 6 * (k1.V + 2 * k2.V + 2 * k3.V + k4.V),
                      s.gamma + dt / 6 * (k1.gamma + 2 * k2.gamma + 2 * k3.gamma + k4.gamma),
                      s.chi + dt / 6 * (k1.chi + 2 * k2.chi + 2 * k3.chi + k4.chi)};
  }
  Workspace workspace(model);
  const RunRecord record = run(model, state, workspace);
  ASSERT_EQ(record.status, RunStatus::completed) << record.message;
  const double altitude_6dof = ecef_to_geodetic(state.bodies[0].r_BF_F_m).height_m;
  const double altitude_3dof = ecef_to_geodetic(three_dof_position(s)).height_m;
  const double speed_6dof = state.bodies[0].v_BF_F_m_s.norm();
  // The sphere has decelerated strongly by 365 s: a meaningful comparison, not two orbits.
  EXPECT_LT(speed_6dof, 0.8 * spec.initial.speed_m_s);
  EXPECT_NEAR(altitude_6dof / altitude_3dof - 1.0, 0.0, 1e-3);
  EXPECT_NEAR(speed_6dof / s.V - 1.0, 0.0, 1e-3);
}

TEST(Dynamics, TerminationAltitudeIsLocatedWithinTheTolerance) {
  CaseSpec spec = point_mass_case(0.92, make_sphere(0.5, 2));
  spec.initial.altitude_m = 120e3;
  spec.initial.speed_m_s = 7500.0;
  spec.initial.flight_path_angle_rad = -2.0 * kRadPerDeg;
  spec.termination.altitude_m = 80e3;
  spec.termination.time_s = 1000.0;
  spec.engine.dt_max_s = 5.0;  // long steps: without event location the overshoot would be kilometres
  const Model model = build_model(spec);
  State state = initial_state(model);
  Workspace workspace(model);
  const RunRecord record = run(model, state, workspace);
  ASSERT_EQ(record.status, RunStatus::completed) << record.message;
  const double h = ecef_to_geodetic(state.bodies[0].r_BF_F_m).height_m;
  EXPECT_NEAR(h, 80e3, spec.engine.event_tolerance_m);
  ASSERT_FALSE(record.events.empty());
  EXPECT_EQ(record.events.back().kind, "termination");
}

TEST(Dynamics, OutputTimesAreExactMultiplesOfTheInterval) {
  CaseSpec spec = point_mass_case(0.92, make_sphere(0.5, 2));
  spec.initial.altitude_m = 120e3;
  spec.initial.speed_m_s = 7500.0;
  spec.termination.time_s = 10.0;
  spec.output.interval_s = 0.3;
  const Model model = build_model(spec);
  State state = initial_state(model);
  Workspace workspace(model);
  const RunRecord record = run(model, state, workspace);
  const BodyTrack& track = record.bodies[0];
  ASSERT_EQ(track.sample_count(), 35u);  // t = 0, 0.3, ..., 9.9 and the 10 s limit
  for (std::size_t k = 0; k + 1 < track.sample_count(); ++k) {
    EXPECT_EQ(track.rows[k * body_sample_width()], static_cast<double>(k) * 0.3);
  }
  EXPECT_EQ(track.rows[34 * body_sample_width()], 10.0);
}

}  // namespace
}  // namespace breakup::engine
