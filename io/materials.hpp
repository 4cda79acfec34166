#pragma once
// The material library: thermal properties by name, read from a TOML file (configs/materials.toml).
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "engine/spec.hpp"

namespace breakup::io {

/// Materials by name.
using MaterialLibrary = std::map<std::string, engine::Material>;

/// Reads a material library: one table per material, keys as in material_keys(). Throws InputError
/// (file:line:column: key) for malformed TOML, unknown keys, wrong types and out-of-range values.
MaterialLibrary load_materials(const std::filesystem::path& file);

/// Every key path the library parser accepts, "<material>.density_kg_m3" etc. (docs/config.md agrees).
std::vector<std::string> material_keys();

}  // namespace breakup::io
