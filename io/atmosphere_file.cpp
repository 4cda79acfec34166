#include "io/atmosphere_file.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <optional>
#include <string>
#include <string_view>

#include "engine/atmosphere.hpp"
#include "io/csv.hpp"
#include "io/errors.hpp"

namespace breakup::io {
namespace {

enum class Key {
  altitude,
  temperature,
  density,
  molar_mass,
  gamma,
  n_N2,
  n_O2,
  n_O,
  n_He,
  n_Ar,
  n_N,
  n_H,
};
constexpr std::size_t key_count = 12;
constexpr std::array<std::string_view, key_count> key_names{
    "altitude_km", "temperature_K", "density_kg_m3", "molar_mass_kg_mol", "gamma",  "n_N2_m3",
    "n_O2_m3",     "n_O_m3",        "n_He_m3",       "n_Ar_m3",           "n_N_m3", "n_H_m3"};

std::string_view name(Key key) {
  return key_names[static_cast<std::size_t>(key)];
}
bool is_species(Key key) {
  return key >= Key::n_N2;
}
bool is_bulk(Key key) {
  return key == Key::density || key == Key::molar_mass || key == Key::gamma;
}

std::optional<Key> key_of(std::string_view text) {
  const auto it = std::find(key_names.begin(), key_names.end(), text);
  if (it == key_names.end()) return std::nullopt;
  return static_cast<Key>(it - key_names.begin());
}

double& species_field(engine::SpeciesNumberDensities& n, Key key) {
  switch (key) {
    case Key::n_N2:
      return n.N2_m3;
    case Key::n_O2:
      return n.O2_m3;
    case Key::n_O:
      return n.O_m3;
    case Key::n_He:
      return n.He_m3;
    case Key::n_Ar:
      return n.Ar_m3;
    case Key::n_N:
      return n.N_m3;
    default:
      return n.H_m3;
  }
}

/// Shortest decimal form that reads back as `value` (for messages quoting a cell).
std::string shortest(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return {buffer.data(), result.ptr};
}

/// The column keys of the header, checked: known, one column set, the required columns present.
std::vector<Key> header_keys(const CsvTable& table) {
  std::vector<Key> keys;
  std::optional<std::size_t> first_bulk, first_species;
  for (std::size_t c = 0; c < table.columns.size(); ++c) {
    const std::optional<Key> key = key_of(table.columns[c]);
    if (!key) {
      throw table.header_error(
          c,
          "unknown column (expected altitude_km, temperature_K and either density_kg_m3, molar_mass_kg_mol "
          "[, gamma] or species n_N2_m3, n_O2_m3, n_O_m3, n_He_m3, n_Ar_m3, n_N_m3, n_H_m3)");
    }
    if (is_bulk(*key) && !first_bulk) first_bulk = c;
    if (is_species(*key) && !first_species) first_species = c;
    keys.push_back(*key);
  }
  if (first_bulk && first_species) {
    throw table.header_error(
        std::max(*first_bulk, *first_species),
        "density/molar-mass columns and species columns cannot be combined; use one set");
  }
  const auto require = [&](Key key) {
    if (std::find(keys.begin(), keys.end(), key) == keys.end())
      throw InputError(table.file, table.header_line, 1, std::string(name(key)), "missing column");
  };
  require(Key::altitude);
  require(Key::temperature);
  if (first_species) return keys;
  if (!first_bulk) {
    throw InputError(table.file, table.header_line, 1, "",
                     "no density columns: give density_kg_m3 and molar_mass_kg_mol, or species columns "
                     "n_<species>_m3");
  }
  require(Key::density);
  require(Key::molar_mass);
  return keys;
}

/// The atmosphere row of CSV row r, its values checked.
engine::AtmosphereRow atmosphere_row(const CsvTable& table, const std::vector<Key>& keys, std::size_t r) {
  engine::AtmosphereRow row;
  engine::SpeciesNumberDensities species;
  double species_sum_m3 = 0.0;
  std::optional<std::size_t> first_species;
  for (std::size_t c = 0; c < keys.size(); ++c) {
    const double value = table.rows[r][c];
    const auto require_above = [&](double minimum, const char* what) {
      if (!(value > minimum)) throw table.cell_error(r, c, what);
    };
    switch (keys[c]) {
      case Key::altitude:
        row.altitude_m = value * 1e3;
        break;
      case Key::temperature:
        require_above(0.0, "temperature must be positive");
        row.temperature_K = value;
        break;
      case Key::density:
        require_above(0.0, "density must be positive");
        row.density_kg_m3 = value;
        break;
      case Key::molar_mass:
        require_above(0.0, "molar mass must be positive");
        row.molar_mass_kg_mol = value;
        break;
      case Key::gamma:
        require_above(1.0, "gamma must be above 1");
        row.gamma = value;
        break;
      default:
        if (value < 0.0) throw table.cell_error(r, c, "number density must not be negative");
        if (!first_species) first_species = c;
        species_sum_m3 += value;
        species_field(species, keys[c]) = value;
        break;
    }
  }
  if (first_species) {
    if (!(species_sum_m3 > 0.0)) {
      throw InputError(table.file, table.lines[r], table.positions[r][*first_species], "",
                       "the species number densities sum to zero");
    }
    row = engine::row_from_composition(row.altitude_m, row.temperature_K, species);
  }
  return row;
}

}  // namespace

std::vector<engine::AtmosphereRow> load_atmosphere_csv(const std::filesystem::path& path) {
  std::vector<Key> keys;
  const CsvTable table = read_csv(path, [&keys](const CsvTable& header) { keys = header_keys(header); });
  const auto altitude = static_cast<std::size_t>(table.find(std::string(name(Key::altitude))));
  std::vector<engine::AtmosphereRow> rows;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const engine::AtmosphereRow row = atmosphere_row(table, keys, r);
    if (!rows.empty() && !(row.altitude_m > rows.back().altitude_m)) {
      throw table.cell_error(r, altitude,
                             "altitudes must be strictly ascending: " + shortest(table.rows[r][altitude]) +
                                 " after " + shortest(table.rows[r - 1][altitude]));
    }
    rows.push_back(row);
  }
  if (rows.size() < 2) {
    throw InputError(table.file, table.lines.back(), 1, "",
                     "at least 2 data rows are needed, found " + std::to_string(rows.size()));
  }
  return rows;
}

}  // namespace breakup::io
