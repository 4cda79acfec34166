#pragma once
// Flow conditions for `breakup aero --sweep`: the rows of an aerodynamic database to evaluate.
#include <filesystem>
#include <vector>

namespace breakup::io {

struct AeroCondition {
  double altitude_km = 0.0;         ///< [km] geometric altitude
  double velocity_m_s = 0.0;        ///< [m/s] speed relative to the air
  double alpha_deg = 0.0;           ///< [deg] angle of attack
  double beta_deg = 0.0;            ///< [deg] sideslip
  double wall_temperature_K = 0.0;  ///< [K] wall temperature
};

/// Reads a CSV with columns altitude_km, velocity_m_s (required) and alpha_deg, beta_deg, wall_temperature_K
/// (optional; 0, 0 and `default_wall_temperature_K` when absent). InputError with file:line:column on bad
/// input.
std::vector<AeroCondition> load_aero_conditions_csv(const std::filesystem::path& path,
                                                    double default_wall_temperature_K);

}  // namespace breakup::io
