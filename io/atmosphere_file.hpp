#pragma once
// Tabulated atmospheres from CSV (NRLMSISE-00 or Earth-GRAM output converted by the user).
//
// Format: comma separated, one header row of column keys, then one row per altitude in strictly ascending
// order, at least two. Lines that are blank or start with '#' are skipped anywhere (use them for provenance).
// Two column sets, in any order, no other columns:
//   a) altitude_km, temperature_K, density_kg_m3, molar_mass_kg_mol [, gamma]   (gamma defaults to 1.4)
//   b) altitude_km, temperature_K and at least one of n_N2_m3, n_O2_m3, n_O_m3, n_He_m3, n_Ar_m3, n_N_m3,
//   n_H_m3
//      (species number densities [1/m^3]; density, mean molar mass and gamma follow from the composition,
//      see engine::row_from_composition).
// Temperatures, densities, molar masses must be positive, gamma above 1, number densities non-negative with a
// positive sum.
// Read by io::read_csv; errors are io::InputError "<file>:<line>:<column>: <column key>: <what is wrong>".
#include <filesystem>
#include <vector>

#include "engine/spec.hpp"

namespace breakup::io {

/// Reads and validates a tabulated atmosphere; rows in SI (altitude in metres). Throws InputError.
std::vector<engine::AtmosphereRow> load_atmosphere_csv(const std::filesystem::path& path);

}  // namespace breakup::io
