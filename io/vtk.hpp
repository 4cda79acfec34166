#pragma once
// ParaView output: a triangle surface with per-panel (cell) fields as VTK XML PolyData (.vtp, ASCII).
#include <filesystem>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "engine/mesh.hpp"

namespace breakup::io {

struct CellField {
  std::string name;                ///< array name, unit suffixed (e.g. "pressure_Pa")
  std::span<const double> values;  ///< one value per triangle
};

/// Writes `mesh` and its cell fields to `path` (atomically). Throws InputError if the file cannot be written.
void write_panel_field_vtp(const std::filesystem::path& path, const engine::TriangleMesh& mesh,
                           const std::vector<CellField>& fields);

}  // namespace breakup::io
