#include "io/mesh_file.hpp"

#include <assimp/MemoryIOWrapper.h>
#include <assimp/config.h>
#include <assimp/mesh.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>

namespace breakup::io {

namespace {

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what) {
  throw MeshError(path.string() + ": " + what);
}

std::string join(const std::vector<std::string>& parts) {
  std::string text;
  for (const std::string& part : parts) text += (text.empty() ? "" : "; ") + part;
  return text;
}

/// Merges the triangles of all meshes of an imported scene (already pre-transformed, so every mesh is
/// in the file's frame). Returns the number of point and line primitives skipped (they bound no volume).
std::size_t merge_triangles(const aiScene& scene, double scale_m, engine::TriangleMesh& into) {
  std::size_t skipped = 0;
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[m];
    const auto offset = static_cast<std::uint32_t>(into.vertices_m.size());
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D& p = mesh.mVertices[v];
      into.vertices_m.emplace_back(scale_m * static_cast<double>(p.x), scale_m * static_cast<double>(p.y),
                                   scale_m * static_cast<double>(p.z));
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) {
        ++skipped;
        continue;
      }
      into.triangles.push_back(
          {offset + face.mIndices[0], offset + face.mIndices[1], offset + face.mIndices[2]});
    }
  }
  return skipped;
}

/// assimp 5.2 decides binary STL only when the size is exactly 84 + 50 n, and otherwise takes a file
/// whose header starts with "solid" (as many CAD exporters write even in binary files) for ASCII, then
/// fails with an unrelated message; and its ASCII reader knows only lower-case keywords. Binary files
/// (those with a NUL byte: never in text) are cut after the n-th facet and ASCII files are lower-cased
/// before parsing. Returns the repair to report, if any.
std::optional<std::string> normalise_stl(const std::filesystem::path& path, std::string& bytes) {
  constexpr std::size_t header_bytes = 84;
  constexpr std::size_t facet_bytes = 50;
  if (bytes.find('\0') == std::string::npos) {
    std::transform(bytes.begin(), bytes.end(), bytes.begin(),
                   [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); });
    if (bytes.find("facet") == std::string::npos) fail(path, "the ASCII STL holds no facets");
    return std::nullopt;
  }
  if (bytes.size() < header_bytes) fail(path, "binary STL shorter than its 84-byte header");
  std::uint32_t facets = 0;
  std::memcpy(&facets, bytes.data() + 80, sizeof facets);  // little-endian, as the format and x86-64
  const std::size_t expected = header_bytes + facet_bytes * static_cast<std::size_t>(facets);
  if (bytes.size() < expected) {
    fail(path, "binary STL truncated: the header announces " + std::to_string(facets) + " facets (" +
                   std::to_string(expected) + " bytes) but the file has " + std::to_string(bytes.size()) +
                   " bytes");
  }
  if (bytes.size() == expected) return std::nullopt;
  const std::size_t extra = bytes.size() - expected;
  bytes.resize(expected);
  return "ignored " + std::to_string(extra) + " bytes after the last of the " + std::to_string(facets) +
         " facets of the binary STL";
}

bool has_stl_extension(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); });
  return extension == ".stl";
}

/// Refuses a PLY header without end_header, and a PLY or OFF header declaring more elements than the file has
/// bytes (each element takes at least one).
void check_declared_counts(const std::filesystem::path& path, const std::string& text) {
  const auto starts_with = [&](std::string_view magic) {
    if (text.size() < magic.size()) return false;
    for (std::size_t i = 0; i < magic.size(); ++i)
      if (std::tolower(static_cast<unsigned char>(text[i])) != magic[i]) return false;
    return true;
  };
  const auto too_many = [&](long double count, const char* what) {
    if (count > static_cast<long double>(text.size()))
      fail(path, std::string("the ") + what + " header declares more elements than the file has bytes (" +
                     std::to_string(static_cast<double>(count)) + " for " + std::to_string(text.size()) +
                     "): a damaged file");
  };
  if (starts_with("ply")) {
    // The header ends at a line that is end_header alone ("end_headerx" kept assimp reading forever too).
    std::istringstream header(text);
    long double total = 0.0L;
    bool ended = false;
    // Every other header line is one of PLY's keywords, and every property type one of PLY's (a property of
    // type "fteat" and a line "prpply" made assimp read forever, found by tests/fuzz).
    const auto known_type = [](const std::string& type) {
      static const std::array<std::string_view, 16> types{
          "char", "uchar", "short", "ushort", "int",   "uint",   "float",   "double",
          "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"};
      return std::find(types.begin(), types.end(), type) != types.end();
    };
    std::size_t line_number = 0;
    std::string not_ply;  // the first line that is not PLY, reported once the header is known to end
    for (std::string line; !ended && std::getline(header, line);) {
      ++line_number;
      line.erase(line.find_last_not_of(" \t\r") + 1);
      ended = line == "end_header";
      std::istringstream words(line);
      std::string keyword, name, count;
      words >> keyword >> name >> count;
      if (keyword == "element" && !count.empty()) total += std::strtold(count.c_str(), nullptr);
      if (ended || line_number == 1 || line.empty()) continue;
      const auto refuse = [&](const std::string& why) {
        if (not_ply.empty())
          not_ply = "line " + std::to_string(line_number) + " of the PLY header " + why + ": '" +
                    line.substr(0, 80) + "' (a damaged file)";
      };
      if (keyword == "property") {
        std::string last;
        words >> last;
        const bool list = name == "list";
        if (list ? !(known_type(count) && known_type(last)) : !known_type(name))
          refuse("has a property of no PLY type");
      } else if (keyword != "format" && keyword != "comment" && keyword != "obj_info" &&
                 keyword != "element") {
        refuse("is none of format, comment, obj_info, element, property, end_header");
      }
    }
    if (!ended) fail(path, "the PLY header has no end_header line (a truncated or damaged file)");
    if (!not_ply.empty()) fail(path, not_ply);
    too_many(total, "PLY");
  } else if (starts_with("off") || starts_with("coff") || starts_with("noff") || starts_with("stoff")) {
    std::istringstream lines(text);
    std::string line;
    std::getline(lines, line);  // the OFF keyword (counts may follow it on the same line)
    std::istringstream rest(line);
    std::string first;
    rest >> first;  // the keyword
    long double vertices = 0.0L, faces = 0.0L;
    if (!(rest >> first)) {
      while (std::getline(lines, line) &&
             (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#')) {
      }
      rest.clear();
      rest.str(line);
      rest >> first;
    }
    std::string second;
    rest >> second;
    vertices = std::strtold(first.c_str(), nullptr);
    faces = std::strtold(second.c_str(), nullptr);
    too_many(std::fabs(vertices) + std::fabs(faces), "OFF");
  }
}

}  // namespace

}  // namespace breakup::io

namespace Assimp {

// Debian's assimp 5.2.5 is built with ASSIMP_BUILD_DEBUG, so a failed internal check (ai_assert) prints and
// aborts the process: tests/fuzz found an OFF file whose triangulation did (TriangulateProcess.cpp:238,
// before aiProcess_ValidateDataStructure refused its faces first: tests/io/mesh_file_test.cpp). This exported
// definition interposes the library's own, which its internal calls reach through the PLT (that file gave
// "assimp internal check failed: numOut != pMesh->mNumFaces" with it), and throws instead:
// Importer::ReadFile catches it as a failed import, and load_mesh_file turns whatever escapes into a
// MeshError.
__attribute__((visibility("default"))) void aiAssertViolation(const char* failed_expression, const char* file,
                                                              int line) {
  throw std::runtime_error(std::string("assimp internal check failed: ") + failed_expression + " (" + file +
                           ":" + std::to_string(line) + ")");
}

}  // namespace Assimp

namespace breakup::io {

engine::TriangleMesh load_mesh_file(const std::filesystem::path& path, double scale_m,
                                    std::vector<std::string>& repairs) {
  if (!(scale_m > 0.0) || !std::isfinite(scale_m)) {
    fail(path, "mesh scale must be a positive finite number of metres per file unit, got " +
                   std::to_string(scale_m));
  }
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    fail(path, std::filesystem::exists(path, error) ? "not a regular file" : "no such mesh file");
  }
  std::ifstream file(path, std::ios::binary);
  if (!file) fail(path, "cannot open the mesh file for reading");

  // Headers that Debian's assimp 5.2.5 mishandles (found by tests/fuzz), refused before it reads them: a PLY
  // header without end_header is read forever, and element counts in a PLY or OFF header are allocated as
  // given (a count of 1e35 faces ran out of memory).
  {
    const std::string text{std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()};
    check_declared_counts(path, text);
    file.clear();
    file.seekg(0);
  }
  Assimp::Importer importer;
  // Only positions matter: without normals, texture coordinates and colours, JoinIdenticalVertices can
  // merge the corners that STL and flat-shaded exports duplicate per face.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS,
                              aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS | aiComponent_COLORS |
                                  aiComponent_TEXCOORDS | aiComponent_BONEWEIGHTS | aiComponent_ANIMATIONS |
                                  aiComponent_TEXTURES | aiComponent_LIGHTS | aiComponent_CAMERAS |
                                  aiComponent_MATERIALS);
  const unsigned flags = aiProcess_RemoveComponent | aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                         aiProcess_PreTransformVertices | aiProcess_ValidateDataStructure;
  const aiScene* scene = nullptr;
  try {
    if (has_stl_extension(path)) {
      std::string bytes{std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()};
      if (!file.good() && !file.eof()) fail(path, "cannot read the mesh file");
      if (const std::optional<std::string> repair = normalise_stl(path, bytes)) repairs.push_back(*repair);
      scene = importer.ReadFileFromMemory(bytes.data(), bytes.size(), flags, "stl");
    } else {
      scene = importer.ReadFile(path.string(), flags);
    }
  } catch (const MeshError&) {
    throw;
  } catch (const std::exception& failure) {  // an internal check of assimp's (aiAssertViolation below)
    fail(path, std::string("cannot read the mesh: ") + failure.what());
  }
  if (scene == nullptr) {
    // assimp names a memory buffer with a placeholder; the file name is already in front.
    std::string reason = importer.GetErrorString();
    const std::string placeholder = std::string(AI_MEMORYIO_MAGIC_FILENAME) + ".stl";
    for (std::size_t at = reason.find(placeholder); at != std::string::npos; at = reason.find(placeholder)) {
      reason.replace(at, placeholder.size(), "the file");
    }
    fail(path, "cannot read the mesh: " + reason);
  }
  if ((scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0) fail(path, "the mesh file is incomplete");

  engine::TriangleMesh mesh;
  const std::size_t skipped = merge_triangles(*scene, scale_m, mesh);
  if (mesh.triangles.empty()) fail(path, "the file holds no triangles");
  if (skipped > 0) {
    repairs.push_back("ignored " + std::to_string(skipped) +
                      " point or line primitives (they bound no volume)");
  }

  // assimp stores coordinates as float (ai_real): corners that an exporter wrote with slightly different
  // digits can land a few float steps apart, far more than 1e-9 of the size. Weld at whichever is larger.
  const engine::Aabb box = engine::bounding_box(mesh);
  const double largest_coordinate_m = box.min_m.cwiseAbs().cwiseMax(box.max_m.cwiseAbs()).maxCoeff();
  const double float_steps_m =
      8.0 * static_cast<double>(std::numeric_limits<float>::epsilon()) * largest_coordinate_m;
  const double weld_tolerance_m = std::max(1e-9 * (box.max_m - box.min_m).norm(), float_steps_m);
  const engine::MeshDiagnosis diagnosis = engine::diagnose_and_repair(mesh, weld_tolerance_m);
  if (!diagnosis.problems.empty()) fail(path, "unusable mesh: " + join(diagnosis.problems));
  repairs.insert(repairs.end(), diagnosis.repairs.begin(), diagnosis.repairs.end());
  return mesh;
}

}  // namespace breakup::io
