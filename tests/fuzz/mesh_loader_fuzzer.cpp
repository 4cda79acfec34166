// libFuzzer target: io::load_mesh_file (assimp, then weld, clean, re-orient) on arbitrary bytes. The first
// byte picks the file's extension, and so assimp's importer: 's' STL, 'o' OBJ, 'p' PLY, 'f' OFF, 'g' glTF,
// anything else binary STL. Bad input must end in io::MeshError.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "io/errors.hpp"
#include "io/mesh_file.hpp"
#include "tests/fuzz/fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const char* extension = ".stl";
  switch (data[0]) {
    case 'o':
      extension = ".obj";
      break;
    case 'p':
      extension = ".ply";
      break;
    case 'f':
      extension = ".off";
      break;
    case 'g':
      extension = ".gltf";
      break;
    default:
      break;
  }
  const auto file = breakup::fuzz::write_input(
      breakup::fuzz::scratch("mesh") / (std::string("mesh") + extension), data + 1, size - 1);
  std::vector<std::string> repairs;
  try {
    breakup::io::load_mesh_file(file, 1.0, repairs);
  } catch (const breakup::io::MeshError&) {
  } catch (const breakup::io::InputError&) {
  }
  return 0;
}
