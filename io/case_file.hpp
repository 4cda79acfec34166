#pragma once
// The case file: one deterministic run described in TOML, parsed once into engine::CaseSpec (SI units,
// radians). Keys and units are documented in docs/config.md.
#include <filesystem>
#include <string>
#include <vector>

#include "engine/spec.hpp"

namespace breakup::io {

/// Reads and validates a case file, its material library, component meshes and tables. Any bad input
/// throws InputError naming file:line:column and the key path; nothing is half-read.
engine::CaseSpec load_case(const std::filesystem::path& case_file);

/// Every key path the case parser accepts ("initial.altitude_km", "component[].shape.radius_m"),
/// including the section and inline tables themselves ("initial", "component[].shape").
std::vector<std::string> case_keys();

/// Loads `case_file` like load_case and returns the key paths (as in case_keys()) that the parser looked
/// up, present in the file or not. Lets a test prove case_keys() is what the parser really reads.
std::vector<std::string> keys_looked_up(const std::filesystem::path& case_file);

}  // namespace breakup::io
