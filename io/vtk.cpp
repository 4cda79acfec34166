#include "io/vtk.hpp"

#include <cassert>
#include <sstream>

#include "io/csv.hpp"

namespace breakup::io {

namespace {

void write_piece(std::ostringstream& out, const engine::TriangleMesh& mesh,
                 const std::vector<CellField>& fields) {
  out << "<Piece NumberOfPoints=\"" << mesh.vertices_m.size() << "\" NumberOfPolys=\""
      << mesh.triangles.size()
      << "\">\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const engine::Vec3& v : mesh.vertices_m) out << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
  out << "</DataArray>\n</Points>\n<Polys>\n<DataArray type=\"Int64\" Name=\"connectivity\" "
         "format=\"ascii\">\n";
  for (const auto& t : mesh.triangles) out << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  out << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t i = 1; i <= mesh.triangles.size(); ++i) out << 3 * i << '\n';
  out << "</DataArray>\n</Polys>\n<CellData>\n";
  for (const CellField& field : fields) {
    assert(field.values.size() == mesh.triangles.size());
    out << "<DataArray type=\"Float64\" Name=\"" << field.name << "\" format=\"ascii\">\n";
    for (double value : field.values) out << value << '\n';
    out << "</DataArray>\n";
  }
  out << "</CellData>\n</Piece>\n";
}

constexpr const char* kPolyDataHeader =
    "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
    "<PolyData>\n";
constexpr const char* kPolyDataFooter = "</PolyData>\n</VTKFile>\n";

}  // namespace

void write_panel_field_vtp(const std::filesystem::path& path, const engine::TriangleMesh& mesh,
                           const std::vector<CellField>& fields) {
  std::ostringstream out;
  out.precision(9);
  out << kPolyDataHeader;
  write_piece(out, mesh, fields);
  out << kPolyDataFooter;
  write_text_file_atomically(path, out.str());
}

void write_surface_pieces_vtp(const std::filesystem::path& path, std::span<const SurfacePiece> pieces) {
  std::ostringstream out;
  out.precision(12);  // metres: micrometre resolution over a few hundred kilometres of floating origin
  out << kPolyDataHeader;
  for (const SurfacePiece& piece : pieces) write_piece(out, *piece.mesh, piece.fields);
  out << kPolyDataFooter;
  write_text_file_atomically(path, out.str());
}

void write_time_series_pvd(const std::filesystem::path& path, std::span<const TimeSeriesEntry> entries) {
  std::ostringstream out;
  out.precision(17);
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" "
         "byte_order=\"LittleEndian\">\n"
         "<Collection>\n";
  for (const TimeSeriesEntry& entry : entries) {
    out << "<DataSet timestep=\"" << entry.t_s << "\" group=\"\" part=\"0\" file=\"" << entry.file
        << "\"/>\n";
  }
  out << "</Collection>\n</VTKFile>\n";
  write_text_file_atomically(path, out.str());
}

}  // namespace breakup::io
