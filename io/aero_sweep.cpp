#include "io/aero_sweep.hpp"

#include "io/csv.hpp"
#include "io/errors.hpp"

namespace breakup::io {

std::vector<AeroCondition> load_aero_conditions_csv(const std::filesystem::path& path,
                                                    double default_wall_temperature_K) {
  const CsvTable table = read_csv(path);
  table.allow_only({"altitude_km", "velocity_m_s", "alpha_deg", "beta_deg", "wall_temperature_K"});
  const int altitude = table.require("altitude_km");
  const int velocity = table.require("velocity_m_s");
  const int alpha = table.find("alpha_deg");
  const int beta = table.find("beta_deg");
  const int wall = table.find("wall_temperature_K");
  std::vector<AeroCondition> conditions;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const std::vector<double>& row = table.rows[r];
    AeroCondition condition{row[altitude], row[velocity], alpha >= 0 ? row[alpha] : 0.0,
                            beta >= 0 ? row[beta] : 0.0, wall >= 0 ? row[wall] : default_wall_temperature_K};
    if (condition.altitude_km < 0.0 || condition.altitude_km > 1000.0) {
      throw InputError(table.file, table.lines[r], 0, "altitude_km", "must be in [0, 1000] km");
    }
    if (condition.velocity_m_s <= 0.0)
      throw InputError(table.file, table.lines[r], 0, "velocity_m_s", "must be > 0");
    if (condition.wall_temperature_K <= 0.0) {
      throw InputError(table.file, table.lines[r], 0, "wall_temperature_K", "must be > 0");
    }
    conditions.push_back(condition);
  }
  return conditions;
}

}  // namespace breakup::io
