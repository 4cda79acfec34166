#pragma once
// ParaView output: triangle surfaces with per-panel (cell) fields as VTK XML PolyData (.vtp, ASCII), and
// ParaView time series (.pvd collections of .vtp files).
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

/// One surface of a multi-piece .vtp: a mesh already posed in the file's frame and its cell fields.
struct SurfacePiece {
  const engine::TriangleMesh* mesh = nullptr;
  std::vector<CellField> fields;  ///< every piece of a file must carry the same field names
};

/// Writes the pieces to `path` as one PolyData with one <Piece> each (atomically). Throws InputError if the
/// file cannot be written.
void write_surface_pieces_vtp(const std::filesystem::path& path, std::span<const SurfacePiece> pieces);

/// One step of a ParaView time series.
struct TimeSeriesEntry {
  double t_s = 0.0;  ///< [s] the step's time
  std::string file;  ///< the step's .vtp, relative to the .pvd
};

/// Writes a ParaView collection (.pvd) listing `entries` in order (atomically).
void write_time_series_pvd(const std::filesystem::path& path, std::span<const TimeSeriesEntry> entries);

}  // namespace breakup::io
