#include "engine/frames.hpp"

#include <GeographicLib/Geocentric.hpp>

#include <cmath>
#include <numbers>

namespace breakup::engine {

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr double kWgs84EquatorialRadius_m = 6378137.0;

}  // namespace

Vec3 geodetic_to_ecef(const Geodetic& point) {
  Vec3 r_F_m;
  GeographicLib::Geocentric::WGS84().Forward(point.latitude_rad * kDegPerRad,
                                             point.longitude_rad * kDegPerRad, point.height_m, r_F_m.x(),
                                             r_F_m.y(), r_F_m.z());
  return r_F_m;
}

Geodetic ecef_to_geodetic(const Vec3& r_F_m) {
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  Geodetic point;
  GeographicLib::Geocentric::WGS84().Reverse(r_F_m.x(), r_F_m.y(), r_F_m.z(), latitude_deg, longitude_deg,
                                             point.height_m);
  point.latitude_rad = latitude_deg / kDegPerRad;
  point.longitude_rad = longitude_deg / kDegPerRad;
  return point;
}

Mat3 rotation_FN(double latitude_rad, double longitude_rad) {
  const double sin_lat = std::sin(latitude_rad), cos_lat = std::cos(latitude_rad);
  const double sin_lon = std::sin(longitude_rad), cos_lon = std::cos(longitude_rad);
  Mat3 R_FN;
  // Columns: north, east, down unit vectors in ECEF components.
  R_FN.col(0) << -sin_lat * cos_lon, -sin_lat * sin_lon, cos_lat;
  R_FN.col(1) << -sin_lon, cos_lon, 0.0;
  R_FN.col(2) << -cos_lat * cos_lon, -cos_lat * sin_lon, -sin_lat;
  return R_FN;
}

Quat quaternion_from_euler_321(double roll_rad, double pitch_rad, double yaw_rad) {
  return Quat(Eigen::AngleAxisd(yaw_rad, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch_rad, Vec3::UnitY()) *
              Eigen::AngleAxisd(roll_rad, Vec3::UnitX()));
}

Vec3 gravity_F(const Vec3& r_F_m, const EnvironmentSpec& environment) {
  const double r2 = r_F_m.squaredNorm();
  const double r = std::sqrt(r2);
  const double mu_over_r3 = environment.mu_m3_s2 / (r2 * r);
  if (environment.gravity == EnvironmentSpec::Gravity::point_mass) return -mu_over_r3 * r_F_m;
  // J2 (physics.md §4.1): k = 1.5 J2 (Re/r)^2, z along the spin axis.
  const double k = 1.5 * environment.j2 * kWgs84EquatorialRadius_m * kWgs84EquatorialRadius_m / r2;
  const double z2_over_r2 = r_F_m.z() * r_F_m.z() / r2;
  const double equatorial = 1.0 + k * (1.0 - 5.0 * z2_over_r2);
  const double polar = 1.0 + k * (3.0 - 5.0 * z2_over_r2);
  return -mu_over_r3 * Vec3(r_F_m.x() * equatorial, r_F_m.y() * equatorial, r_F_m.z() * polar);
}

}  // namespace breakup::engine
