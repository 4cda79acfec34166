#include "io/vtk.hpp"

#include <cassert>
#include <sstream>

#include "io/csv.hpp"

namespace breakup::io {

void write_panel_field_vtp(const std::filesystem::path& path, const engine::TriangleMesh& mesh,
                           const std::vector<CellField>& fields) {
  std::ostringstream out;
  out.precision(9);
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      << "<PolyData>\n<Piece NumberOfPoints=\"" << mesh.vertices_m.size() << "\" NumberOfPolys=\""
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
  out << "</CellData>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  write_text_file_atomically(path, out.str());
}

}  // namespace breakup::io
