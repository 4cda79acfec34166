// `breakup export-vtk`: a two-body run written as a ParaView time series, in the Earth-fixed frame and in
// a body's frame.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "engine/engine.hpp"
#include "io/io.hpp"
#include "tests/support/support.hpp"

namespace fs = std::filesystem;
using namespace breakup;

namespace {

std::string read(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// The pieces of a .vtp written by io::write_surface_pieces_vtp: each piece's points.
std::vector<std::vector<engine::Vec3>> read_pieces(const fs::path& path) {
  const std::string text = read(path);
  std::vector<std::vector<engine::Vec3>> pieces;
  const std::regex piece(R"re(<Piece NumberOfPoints="(\d+)")re");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), piece); it != std::sregex_iterator(); ++it) {
    const std::size_t count = std::stoul((*it)[1]);
    const std::size_t points = text.find("format=\"ascii\">\n", static_cast<std::size_t>(it->position()));
    std::istringstream values(text.substr(points + 16));
    std::vector<engine::Vec3>& vertices = pieces.emplace_back(count);
    for (engine::Vec3& v : vertices) values >> v.x() >> v.y() >> v.z();
  }
  return pieces;
}

struct PvdEntry {
  double t_s;
  std::string file;
};

std::vector<PvdEntry> read_pvd(const fs::path& path) {
  const std::string text = read(path);
  std::vector<PvdEntry> entries;
  const std::regex entry(R"re(<DataSet timestep="([^"]+)" group="" part="0" file="([^"]+)"/>)re");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), entry); it != std::sregex_iterator(); ++it) {
    entries.push_back({std::stod((*it)[1]), (*it)[2]});
  }
  return entries;
}

}  // namespace

TEST(ExportVtk, TwoBodyRunInTheEarthAndBodyFrames) {
  const fs::path dir = test::fresh_temp_dir("export_vtk");
  const fs::path case_file = test::write_file(dir / "two_cubes.toml", test::two_cubes_short_case());
  std::string output;
  const std::string binary = test::breakup_binary().string();
  ASSERT_EQ(
      test::run_command(binary + " run " + case_file.string() + " -o " + (dir / "run").string(), output), 0)
      << output;
  ASSERT_EQ(test::run_command(
                binary + " export-vtk " + (dir / "run").string() + " -o " + (dir / "earth").string(), output),
            0)
      << output;
  ASSERT_EQ(test::run_command(binary + " export-vtk " + (dir / "run").string() + " --frame front_cube -o " +
                                  (dir / "front").string(),
                              output),
            0)
      << output;

  // The meshes: the joined pair before the split, each cube after (engine::build_body, as the run builds
  // them).
  const engine::Model model = engine::build_model(io::load_case(case_file));
  const std::size_t joined_vertices = model.bodies.front().mesh_B.vertices_m.size();
  const std::vector<std::size_t> front{0}, rear{1};
  const std::size_t front_vertices = engine::build_body(model, front).mesh_B.vertices_m.size();
  const std::size_t rear_vertices = engine::build_body(model, rear).mesh_B.vertices_m.size();
  const engine::RunRecord record = io::read_run_file(dir / "run" / "run.h5");
  double split_s = -1.0, end_s = 0.0;
  for (const engine::Event& event : record.events) {
    if (event.kind == "fragmentation") split_s = event.t_s;
    if (event.kind == "termination") end_s = event.t_s;
  }
  ASSERT_GT(split_s, 1.0);
  ASSERT_GT(end_s, split_s + 2.0);

  for (const fs::path& series : {dir / "earth", dir / "front"}) {
    const std::vector<PvdEntry> entries = read_pvd(series / "surfaces.pvd");
    // One file per output sample (interval 1 s from t = 0) and the final state.
    ASSERT_EQ(entries.size(), static_cast<std::size_t>(std::floor(end_s)) + 2) << series;
    EXPECT_EQ(entries.back().t_s, end_s);
    std::vector<engine::Vec3>
        first_front;  // the front cube's vertices in its own frame, first sample after the split
    for (std::size_t k = 0; k < entries.size(); ++k) {
      EXPECT_EQ(entries[k].t_s, k + 1 < entries.size() ? static_cast<double>(k) : end_s);
      ASSERT_TRUE(fs::exists(series / entries[k].file)) << entries[k].file;
      const auto pieces = read_pieces(series / entries[k].file);
      if (entries[k].t_s < split_s) {
        ASSERT_EQ(pieces.size(), 1u);
        EXPECT_EQ(pieces[0].size(), joined_vertices);
      } else {
        ASSERT_EQ(pieces.size(), 2u);  // bodies in order of their smallest component: front, rear
        EXPECT_EQ(pieces[0].size(), front_vertices);
        EXPECT_EQ(pieces[1].size(), rear_vertices);
        if (series == dir / "front") {
          if (first_front.empty()) first_front = pieces[0];
          for (std::size_t v = 0; v < first_front.size(); ++v) {
            EXPECT_LT((pieces[0][v] - first_front[v]).norm(), 1e-9)
                << "t " << entries[k].t_s << " vertex " << v;
          }
        }
      }
    }
    ASSERT_FALSE(first_front.empty() && series == dir / "front");
  }
  // In the front cube's frame its vertices are those of the component in the vehicle frame (x in [0, 1]).
  const auto front_pieces = read_pieces(dir / "front" / read_pvd(dir / "front" / "surfaces.pvd").back().file);
  for (const engine::Vec3& v : front_pieces[0]) {
    EXPECT_NEAR(std::abs(v.x() - 0.5), 0.5, 1e-9);
    EXPECT_NEAR(std::max(std::abs(v.y()), std::abs(v.z())), 0.5, 1e-9);
  }
  // In the Earth-fixed frame the origin is the first body's centre of mass at t = 0: the first sample's
  // vertices are within the joined body's bounding radius of it.
  const auto earth_first = read_pieces(dir / "earth" / read_pvd(dir / "earth" / "surfaces.pvd").front().file);
  for (const engine::Vec3& v : earth_first[0]) {
    EXPECT_LE(v.norm(), model.bodies.front().bounding_radius_m + 1e-9);
  }
}
