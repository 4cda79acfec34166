// Mesh files through assimp: each format of a known box, repairs reported, bad files named.
#include "io/mesh_file.hpp"

#include "engine/mesh.hpp"
#include "tests/support/support.hpp"

#include <gtest/gtest.h>

#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#endif

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

namespace breakup::io {
namespace {

using engine::Vec3;

// The test box: [0, 1] x [0, 2] x [0, 3], so V = 1 * 2 * 3 = 6 and the centroid is (0.5, 1, 1.5).
const std::array<Vec3, 8> corners = [] {
  std::array<Vec3, 8> c;
  for (int k = 0; k < 8; ++k)
    c[static_cast<std::size_t>(k)] = Vec3((k & 1) ? 1.0 : 0.0, (k & 2) ? 2.0 : 0.0, (k & 4) ? 3.0 : 0.0);
  return c;
}();

// Six faces as quads of corner indices, counter-clockwise seen from outside.
constexpr std::array<std::array<int, 4>, 6> faces{{{0, 4, 6, 2},    // -x
                                                   {1, 3, 7, 5},    // +x
                                                   {0, 1, 5, 4},    // -y
                                                   {2, 6, 7, 3},    // +y
                                                   {0, 2, 3, 1},    // -z
                                                   {4, 5, 7, 6}}};  // +z

/// The 12 triangles of the box; `reversed_triangle` (if in 0..11) is written with the wrong winding.
std::vector<std::array<Vec3, 3>> box_triangles(int reversed_triangle) {
  std::vector<std::array<Vec3, 3>> triangles;
  for (const auto& q : faces) {
    for (const auto& t : {std::array<int, 3>{q[0], q[1], q[2]}, std::array<int, 3>{q[0], q[2], q[3]}}) {
      triangles.push_back({corners[static_cast<std::size_t>(t[0])], corners[static_cast<std::size_t>(t[1])],
                           corners[static_cast<std::size_t>(t[2])]});
      if (static_cast<int>(triangles.size()) - 1 == reversed_triangle)
        std::swap(triangles.back()[1], triangles.back()[2]);
    }
  }
  return triangles;
}

std::string ascii_stl(int reversed_triangle) {
  std::ostringstream out;
  out << "solid box\n";
  for (const auto& t : box_triangles(reversed_triangle)) {
    out << "  facet normal 0 0 0\n    outer loop\n";
    for (const Vec3& p : t) out << "      vertex " << p.x() << " " << p.y() << " " << p.z() << "\n";
    out << "    endloop\n  endfacet\n";
  }
  out << "endsolid box\n";
  return out.str();
}

/// Binary STL (80-byte header, uint32 count, per facet 12 little-endian floats and a uint16). The header
/// starts with "solid", as many CAD exporters write it: a reader must not take it for ASCII.
void write_binary_stl(const std::filesystem::path& path, int reversed_triangle) {
  const auto triangles = box_triangles(reversed_triangle);
  std::string bytes(80, ' ');
  bytes.replace(0, 24, "solid exported by a CAD ");
  const auto append = [&bytes](const void* data, std::size_t size) {
    bytes.append(static_cast<const char*>(data), size);
  };
  const auto count = static_cast<std::uint32_t>(triangles.size());
  append(&count, sizeof count);
  for (const auto& t : triangles) {
    std::array<float, 12> values{};
    for (std::size_t v = 0; v < 3; ++v) {
      for (std::size_t axis = 0; axis < 3; ++axis)
        values[3 + 3 * v + axis] = static_cast<float>(t[v][static_cast<Eigen::Index>(axis)]);
    }
    append(values.data(), sizeof values);
    const std::uint16_t attributes = 0;
    append(&attributes, sizeof attributes);
  }
  std::ofstream(path, std::ios::binary) << bytes;
}

std::string read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// OBJ with shared vertices and quad faces (1-based indices); face `reversed_face` has the wrong winding.
std::string obj(int reversed_face) {
  std::ostringstream out;
  out << "# box\no box\n";
  for (const Vec3& p : corners) out << "v " << p.x() << " " << p.y() << " " << p.z() << "\n";
  for (std::size_t f = 0; f < faces.size(); ++f) {
    std::array<int, 4> q = faces[f];
    if (static_cast<int>(f) == reversed_face) std::swap(q[1], q[3]);
    out << "f " << q[0] + 1 << " " << q[1] + 1 << " " << q[2] + 1 << " " << q[3] + 1 << "\n";
  }
  return out.str();
}

std::string ply() {
  std::ostringstream out;
  out << "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
         "element face 6\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Vec3& p : corners) out << p.x() << " " << p.y() << " " << p.z() << "\n";
  for (const auto& q : faces) out << "4 " << q[0] << " " << q[1] << " " << q[2] << " " << q[3] << "\n";
  return out.str();
}

void expect_box(const engine::TriangleMesh& mesh, double scale) {
  EXPECT_EQ(mesh.triangles.size(), 12U);
  EXPECT_EQ(mesh.vertices_m.size(), 8U);
  const engine::MassProperties props = engine::compute_mass_properties(mesh);
  const double volume = 6.0 * scale * scale * scale;
  EXPECT_NEAR(props.volume_m3, volume, 1e-12 * volume);
  EXPECT_LE((props.centroid_m - scale * Vec3(0.5, 1.0, 1.5)).norm(), 1e-12 * scale);
}

bool contains(const std::vector<std::string>& messages, const std::string& fragment) {
  for (const std::string& m : messages) {
    if (m.find(fragment) != std::string::npos) return true;
  }
  return false;
}

std::string load_error(const std::filesystem::path& path) {
  std::vector<std::string> repairs;
  try {
    load_mesh_file(path, 1.0, repairs);
  } catch (const MeshError& e) {
    return e.what();
  }
  return "no MeshError";
}

TEST(MeshFile, AsciiStlIsWeldedAndReoriented) {
  const auto path = test::write_file(test::fresh_temp_dir("mesh_file") / "box.stl", ascii_stl(5));
  std::vector<std::string> repairs;
  const engine::TriangleMesh mesh = load_mesh_file(path, 1.0, repairs);
  expect_box(mesh, 1.0);
  EXPECT_TRUE(contains(repairs, "re-oriented 1 of 12 triangles")) << ::testing::PrintToString(repairs);
}

TEST(MeshFile, CornersWrittenOneFloatStepApartAreWelded) {
  // An exporter printing each facet's corners separately may round them differently: "3" and
  // "3.0000002" are adjacent floats (float epsilon 1.19e-7), 2.4e-7 m apart - a hundred times more than
  // 1e-9 of this box's 3.7 m diagonal.
  std::string text = ascii_stl(-1);
  std::size_t replaced = 0;
  for (std::size_t at = text.find(" 3\n"); at != std::string::npos && replaced < 6;
       at = text.find(" 3\n", at + 1)) {
    if (replaced++ % 2 == 0) text.replace(at, 3, " 3.0000002\n");
  }
  const auto path = test::write_file(test::fresh_temp_dir("mesh_file") / "rounded.stl", text);
  std::vector<std::string> repairs;
  const engine::TriangleMesh mesh = load_mesh_file(path, 1.0, repairs);
  EXPECT_EQ(mesh.triangles.size(), 12U);
  EXPECT_EQ(mesh.vertices_m.size(), 8U);
  // The weld keeps the first copy seen, possibly a displaced one: a corner moved by d changes the volume
  // by at most d times the area around it, so |dV| <= 2.4e-7 m * 22 m^2 (the box's whole surface).
  EXPECT_NEAR(engine::compute_mass_properties(mesh).volume_m3, 6.0, 2.4e-7 * 22.0);
}

TEST(MeshFile, BinaryStlWithASolidHeader) {
  const auto path = test::fresh_temp_dir("mesh_file") / "box.stl";
  write_binary_stl(path, -1);
  std::vector<std::string> repairs;
  expect_box(load_mesh_file(path, 1.0, repairs), 1.0);
  EXPECT_FALSE(contains(repairs, "re-oriented")) << ::testing::PrintToString(repairs);
}

TEST(MeshFile, BinaryStlWithTrailingBytesIsNotTakenForAscii) {
  // assimp 5.2 reads such a file (size != 84 + 50 n, header "solid...") as ASCII and finds no meshes.
  const auto dir = test::fresh_temp_dir("mesh_file");
  write_binary_stl(dir / "exact.stl", -1);
  const auto padded =
      test::write_file(dir / "padded.STL", read_bytes(dir / "exact.stl") + std::string(4, '\0'));
  std::vector<std::string> repairs;
  expect_box(load_mesh_file(padded, 1.0, repairs), 1.0);
  EXPECT_EQ(repairs,
            std::vector<std::string>{"ignored 4 bytes after the last of the 12 facets of the binary STL"});

  const std::string exact = read_bytes(dir / "exact.stl");
  const auto truncated = test::write_file(dir / "truncated.stl", exact.substr(0, exact.size() - 10));
  EXPECT_EQ(load_error(truncated),
            truncated.string() +
                ": binary STL truncated: the header announces 12 facets (684 bytes) but the "
                "file has 674 bytes");
}

TEST(MeshFile, UpperCaseAsciiStl) {
  std::string text = ascii_stl(-1);
  std::transform(text.begin(), text.end(), text.begin(),
                 [](char c) { return static_cast<char>(std::toupper(c)); });
  const auto path = test::write_file(test::fresh_temp_dir("mesh_file") / "upper.stl", text);
  std::vector<std::string> repairs;
  expect_box(load_mesh_file(path, 1.0, repairs), 1.0);
}

TEST(MeshFile, ObjQuadsAreTriangulatedAndScaled) {
  const auto path = test::write_file(test::fresh_temp_dir("mesh_file") / "box.obj", obj(2));
  std::vector<std::string> repairs;
  expect_box(load_mesh_file(path, 1e-3, repairs), 1e-3);  // millimetres
  EXPECT_TRUE(contains(repairs, "re-oriented 2 of 12 triangles")) << ::testing::PrintToString(repairs);
}

TEST(MeshFile, AsciiPly) {
  const auto path = test::write_file(test::fresh_temp_dir("mesh_file") / "box.ply", ply());
  std::vector<std::string> repairs;
  expect_box(load_mesh_file(path, 1.0, repairs), 1.0);
  EXPECT_TRUE(repairs.empty()) << ::testing::PrintToString(repairs);
}

TEST(MeshFile, InsideOutFileIsFlipped) {
  std::string text = obj(-1);
  // Every face reversed: the whole box is inside out.
  std::ostringstream reversed;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("f ", 0) == 0) {
      std::istringstream f(line.substr(2));
      std::vector<std::string> ids{std::istream_iterator<std::string>(f),
                                   std::istream_iterator<std::string>()};
      line = "f " + ids[3] + " " + ids[2] + " " + ids[1] + " " + ids[0];
    }
    reversed << line << "\n";
  }
  const auto path = test::write_file(test::fresh_temp_dir("mesh_file") / "inside_out.obj", reversed.str());
  std::vector<std::string> repairs;
  expect_box(load_mesh_file(path, 1.0, repairs), 1.0);
  EXPECT_TRUE(contains(repairs, "inside out")) << ::testing::PrintToString(repairs);
}

TEST(MeshFile, MissingGarbageAndOpenFilesNameTheFile) {
  const auto dir = test::fresh_temp_dir("mesh_file");
  const auto missing = dir / "missing.stl";
  EXPECT_NE(load_error(missing).find(missing.string() + ": no such mesh file"), std::string::npos)
      << load_error(missing);

  const auto garbage = test::write_file(dir / "garbage.stl", "this is not a mesh \x01\x02\x03 at all\n");
  const std::string garbage_error = load_error(garbage);
  EXPECT_EQ(garbage_error.rfind(garbage.string() + ": ", 0), 0U) << garbage_error;

  const auto no_facets = test::write_file(dir / "no_facets.stl", "solid empty\nendsolid empty\n");
  EXPECT_EQ(load_error(no_facets), no_facets.string() + ": the ASCII STL holds no facets");

  std::string open_box = obj(-1);
  open_box.erase(open_box.rfind("f "));  // drop the last face (+z)
  const auto open = test::write_file(dir / "open.obj", open_box);
  const std::string open_error = load_error(open);
  EXPECT_NE(open_error.find(open.string() + ": unusable mesh: not closed: 4 boundary edges"),
            std::string::npos)
      << open_error;

  const auto box = test::write_file(dir / "box.obj", obj(-1));
  std::vector<std::string> repairs;
  EXPECT_THROW(load_mesh_file(box, 0.0, repairs), MeshError);
  EXPECT_THROW(load_mesh_file(dir, 1.0, repairs), MeshError);
}

// Found by tests/fuzz (fuzz_mesh_loader): an ASCII STL facet with one vertex in its loop. The
// reader refuses it with a MeshError naming the file; assimp 5.2.5 leaks the partial mesh of the facet it
// gave up on (a leak inside libassimp, not a crash: tests/fuzz/lsan.supp), so LeakSanitizer is paused around
// the call.
TEST(MeshFile, FuzzFoundFacetWithOneVertexIsAMeshError) {
  std::string text = ascii_stl(-1);
  const std::size_t loop = text.find("outer loop\n", text.find("endfacet")) + 11;
  const std::size_t end = text.find("endloop", loop);
  text.replace(loop, end - loop, "      vertex 1 0 0\n    ");
  const auto file = test::write_file(test::fresh_temp_dir("mesh_fuzz") / "one_vertex.stl", text);
#if defined(__SANITIZE_ADDRESS__)
  __lsan_disable();
#endif
  const std::string error = load_error(file);
#if defined(__SANITIZE_ADDRESS__)
  __lsan_enable();
#endif
  EXPECT_EQ(error.rfind(file.string() + ": ", 0), 0U) << error;
  EXPECT_NE(error, "no MeshError");
}

// Found by tests/fuzz (fuzz_mesh_loader): OFF files with damaged face lines. Debian's
// assimp 5.2.5 left faces without indices, which its triangulation then failed an internal check on (abort,
// rc 134 from `breakup inspect`: the first file) or read through a null pointer (SIGSEGV: the second). Its
// data-structure validation (aiProcess_ValidateDataStructure, run first) now refuses both; an internal check
// that still fails throws (io/mesh_file.cpp aiAssertViolation) instead of aborting.
TEST(MeshFile, FuzzFoundOffFacesWithoutIndicesAreAMeshError) {
  const auto dir = test::fresh_temp_dir("mesh_fuzz");
  const std::string cube = "OFF\n8 12 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n";
  const auto aborted =
      test::write_file(dir / "garbage_count.off",
                       cube +
                           "3 0 2 1\n3 0 3 2\n3 4 5 6\n3 "
                           "\xff\xff\xff\xff\xff\xff\xff"
                           "B0 1 5\n3 0 5 4\n3 1 2 6\n3 1 6 5\n3 2 3 7\n3 2 7 6\n3 3 0 4\n3 3 4 7\n");
  const auto crashed = test::write_file(
      dir / "short_face.off",
      "OFF\n8 12 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0  3 2\n3 4 5 6\n3 4 6 7\n3 0 1 5\n3 0 5 4\n3 1 2 6\n"
      "\xcc"
      " 1 6 5\n3 2 3 7\n3 2 7 6\n3 3 0 4\n0 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3( 1 1"
      "\xb5"
      " 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 0 1\nf 1 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 3 3 "
      "4 7\n");
#if defined(__SANITIZE_ADDRESS__)
  __lsan_disable();
#endif
  const std::string aborted_error = load_error(aborted), crashed_error = load_error(crashed);
#if defined(__SANITIZE_ADDRESS__)
  __lsan_enable();
#endif
  EXPECT_EQ(
      aborted_error,
      aborted.string() + ": cannot read the mesh: Validation failed: aiMesh::mFaces[11].mIndices is nullptr");
  EXPECT_EQ(
      crashed_error,
      crashed.string() + ": cannot read the mesh: Validation failed: aiMesh::mFaces[5].mIndices is nullptr");
}

// Found by tests/fuzz (fuzz_mesh_loader): a PLY file whose header never ends (end_header damaged
// or cut off). Debian's assimp 5.2.5 read it forever: `breakup inspect` hung; it is refused before assimp
// sees it.
TEST(MeshFile, FuzzFoundPlyWithoutEndHeaderIsRefusedNotReadForever) {
  const auto dir = test::fresh_temp_dir("mesh_fuzz");
  const auto cut =
      test::write_file(dir / "cut.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n");
  EXPECT_EQ(load_error(cut),
            cut.string() + ": the PLY header has no end_header line (a truncated or damaged file)");
  const auto damaged =
      test::write_file(dir / "damaged.ply", "ply\nformat ascii 1.0\nelement vertex 8\nend_hred0ea\n0 0 0\n");
  EXPECT_EQ(load_error(damaged),
            damaged.string() + ": the PLY header has no end_header line (a truncated or damaged file)");
  const auto glued = test::write_file(
      dir / "glued.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_headerx0\n");
  EXPECT_EQ(load_error(glued),
            glued.string() + ": the PLY header has no end_header line (a truncated or damaged file)");
}

// Found by tests/fuzz (fuzz_mesh_loader): a PLY header with end_header but a property of type "fteat" and a
// line "prpply" kept Debian's assimp reading past the header for more than the fuzzer's 30 s; header lines
// that are not PLY, and property types that are none of PLY's, are refused first.
TEST(MeshFile, FuzzFoundPlyHeaderLinesThatAreNotPlyAreRefused) {
  const auto dir = test::fresh_temp_dir("mesh_fuzz");
  const auto type =
      test::write_file(dir / "type.ply",
                       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty fteat y\n"
                       "end_header\n0 0\n");
  EXPECT_EQ(load_error(type),
            type.string() +
                ": line 5 of the PLY header has a property of no PLY type: 'property fteat y' (a "
                "damaged file)");
  const auto keyword = test::write_file(dir / "keyword.ply",
                                        "ply\nformat ascii 1.0\nelement vertex 1\nprpply\nproperty float x\n"
                                        "end_header\n0\n");
  EXPECT_EQ(load_error(keyword),
            keyword.string() +
                ": line 4 of the PLY header is none of format, comment, obj_info, element, "
                "property, end_header: 'prpply' (a damaged file)");
  const auto list = test::write_file(dir / "list.ply",
                                     "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar vade idx\n"
                                     "end_header\n0\n");
  EXPECT_EQ(
      load_error(list).rfind(list.string() + ": line 4 of the PLY header has a property of no PLY type", 0),
      0U)
      << load_error(list);
}

// Found by tests/fuzz (fuzz_mesh_loader): an OFF header declaring 1.2e35 faces. Debian's assimp
// allocated them as declared and ran out of memory; counts beyond the file's size are refused first.
TEST(MeshFile, FuzzFoundHeaderCountsBeyondTheFileAreRefused) {
  const auto dir = test::fresh_temp_dir("mesh_fuzz");
  const auto off =
      test::write_file(dir / "huge.off", "OFF\n8 124444444444444444444444444444444444 0\n0 0 0\n1 0 0\n");
  EXPECT_EQ(load_error(off).rfind(
                off.string() + ": the OFF header declares more elements than the file has bytes (", 0),
            0U)
      << load_error(off);
  const auto ply = test::write_file(dir / "huge.ply",
                                    "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\n"
                                    "property float y\nproperty float z\nend_header\n0 0 0\n");
  EXPECT_EQ(load_error(ply).rfind(
                ply.string() + ": the PLY header declares more elements than the file has bytes (", 0),
            0U)
      << load_error(ply);
}

}  // namespace
}  // namespace breakup::io
