#pragma once
// Earth frames: WGS-84 geodetic <-> Earth-fixed (F, ECEF), local North-East-Down (N), gravity.
// Convention (docs/conventions.md): q_XY maps Y components to X components, v_X = q_XY * v_Y.
#include <Eigen/Geometry>

#include "engine/mesh.hpp"
#include "engine/spec.hpp"

namespace breakup::engine {

using Quat = Eigen::Quaterniond;

struct Geodetic {
  double latitude_rad = 0.0;   ///< [rad] WGS-84 geodetic latitude
  double longitude_rad = 0.0;  ///< [rad] east positive
  double height_m = 0.0;       ///< [m] above the WGS-84 ellipsoid
};

/// ECEF position of a geodetic point (WGS-84, GeographicLib::Geocentric).
Vec3 geodetic_to_ecef(const Geodetic& point);

/// Geodetic coordinates of an ECEF position (WGS-84, GeographicLib's closed-form inverse).
Geodetic ecef_to_geodetic(const Vec3& r_F_m);

/// Rotation mapping local North-East-Down components to ECEF components at a geodetic point.
Mat3 rotation_FN(double latitude_rad, double longitude_rad);

/// Quaternion q_NB from 3-2-1 Euler angles (yaw about z, then pitch about y, then roll about x).
Quat quaternion_from_euler_321(double roll_rad, double pitch_rad, double yaw_rad);

/// Gravitational acceleration in ECEF [m/s^2]: point mass, plus J2 when asked.
Vec3 gravity_F(const Vec3& r_F_m, const EnvironmentSpec& environment);

}  // namespace breakup::engine
