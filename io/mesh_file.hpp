#pragma once
// Triangle meshes from files (STL ASCII and binary, OBJ, PLY, glTF and the other formats assimp reads).
#include "engine/mesh.hpp"

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace breakup::io {

/// A mesh file that cannot be used; the message starts with the file name and says what is wrong.
struct MeshError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Reads every triangle of every mesh in `path` (node transforms baked in, point and line primitives
/// dropped), multiplies coordinates by `scale_m` [m per file unit], then welds, cleans and re-orients
/// with engine::diagnose_and_repair. Weld tolerance: 1e-9 of the bounding-box diagonal, or 8 float
/// steps of the largest coordinate if larger (assimp reads coordinates in single precision). The
/// repairs made are appended to `repairs`. Throws MeshError when the file cannot be read or parsed,
/// holds no triangles, or the mesh is not a closed, orientable solid after repair.
engine::TriangleMesh load_mesh_file(const std::filesystem::path& path, double scale_m,
                                    std::vector<std::string>& repairs);

}  // namespace breakup::io
