// `breakup export-vtk RUN_DIR [--frame earth|BODY] [-o DIR]`: the body surfaces of a run over time as a
// ParaView time series (one .vtp per output sample, one .pvd). run.h5 holds poses, not meshes: the meshes
// are rebuilt from the case text stored in run.h5 (the text as run, overrides included), and each sample's
// bodies from the triggers fired by then (the run's fragmentation events).
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "campaign/campaign.hpp"
#include "campaign/cli_common.hpp"
#include "engine/engine.hpp"
#include "io/campaign_file.hpp"
#include "io/io.hpp"

namespace breakup::campaign {

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace {

/// The case as run: the stored text, loaded where the case file was (its materials and meshes are found
/// relative to it). The file itself when its text is unchanged, else a temporary copy beside it.
engine::CaseSpec stored_case(const io::RunFileMetadata& meta, const fs::path& run_file) {
  const fs::path case_path = meta.case_path;
  std::error_code error;
  if (fs::is_regular_file(case_path, error) && io::read_text_file(case_path) == meta.case_text) {
    return io::load_case(case_path);
  }
  const fs::path folder = case_path.has_parent_path() ? case_path.parent_path() : fs::path(".");
  if (!fs::is_directory(folder, error)) {
    throw UsageError(run_file.string() + ": the case's folder " + folder.string() +
                     " (for its materials and meshes) does not exist" +
                     (case_path.is_relative()
                          ? "; the file stores the case path as typed (an older run file): run export-vtk "
                            "from the folder the run was started in"
                          : ""));
  }
  const fs::path copy = folder / (".export-vtk-" + std::to_string(::getpid()) + ".toml");
  io::write_text_file_atomically(copy, meta.case_text);
  struct Remove {
    fs::path path;
    ~Remove() {
      std::error_code ignored;
      fs::remove(path, ignored);
    }
  } remove{copy};
  return io::load_case(copy);
}

/// Names of the triggers behind one fragmentation event ("<trigger>, <trigger>: parent -> children").
std::vector<std::string> event_triggers(const std::string& detail) {
  std::vector<std::string> names;
  const std::string causes = detail.substr(0, detail.find(": "));
  for (std::size_t start = 0; start <= causes.size();) {
    const std::size_t end = std::min(causes.find(", ", start), causes.size());
    names.push_back(causes.substr(start, end - start));
    start = end + 2;
  }
  return names;
}

/// Row of `track` at time t (the last one: a split records the parent's last and the child's first row at
/// the same time), or none.
std::optional<std::size_t> row_at(const engine::BodyTrack& track, double t_s) {
  const std::size_t width = engine::body_sample_width();
  std::optional<std::size_t> found;
  for (std::size_t row = 0; row < track.sample_count(); ++row) {
    if (track.rows[row * width] == t_s) found = row;
  }
  return found;
}

struct Pose {
  engine::Vec3 r_BF_F_m;
  engine::Quat q_FB;
};

Pose pose_of(const engine::BodyTrack& track, std::size_t row) {
  const double* values = track.rows.data() + row * engine::body_sample_width();
  const double* r = values + engine::body_sample_offset("r_BF_F_m");
  const double* q = values + engine::body_sample_offset("q_FB_wxyz");
  return {engine::Vec3(r[0], r[1], r[2]), engine::Quat(q[0], q[1], q[2], q[3]).normalized()};
}

/// The component that names the --frame body: a [[body_name]] name or a component name.
std::size_t frame_component(const engine::Model& model, const std::string& frame) {
  for (const engine::BodyNameSpec& entry : model.body_names) {
    if (entry.name == frame) return entry.component;
  }
  for (std::size_t c = 0; c < model.components.size(); ++c) {
    if (model.components[c].name == frame) return c;
  }
  throw UsageError("breakup export-vtk: --frame " + frame +
                   ": neither \"earth\", a [[body_name]] name nor a component of the case");
}

}  // namespace

int command_export_vtk(const std::vector<std::string>& args) {
  po::options_description options("breakup export-vtk options");
  std::string run_dir, frame = "earth", output;
  bool force = false;
  options.add_options()("run", po::value(&run_dir)->required(), "run directory (holds run.h5)")(
      "frame", po::value(&frame),
      "\"earth\" (ECEF axes, origin at the first body's start) or a body: a [[body_name]] name or a "
      "component, whose vehicle frame the surfaces are drawn in")(
      "output,o", po::value(&output), "output directory (default RUN_DIR/vtk_<frame>)")(
      "force", po::bool_switch(&force), "overwrite a non-empty output directory");
  po::positional_options_description positional;
  positional.add("run", 1);
  po::variables_map values;
  if (!parse_options("export-vtk", "RUN_DIR [--frame earth|BODY] [-o DIR] [--force]", options, positional,
                     args, values))
    return kExitOk;
  if (output.empty()) output = (fs::path(run_dir) / ("vtk_" + frame)).string();

  const fs::path run_file = fs::path(run_dir) / "run.h5";
  io::RunFileMetadata meta;
  const engine::RunRecord record = io::read_run_file(run_file, &meta);
  const engine::CaseSpec spec = stored_case(meta, run_file);
  const engine::Model model = engine::build_model(spec);
  const bool earth = frame == "earth";
  const std::size_t reference_component = earth ? 0 : frame_component(model, frame);
  check_output_directory(output, force);
  if (record.bodies.empty() || record.bodies.front().sample_count() == 0) {
    throw UsageError(run_file.string() + ": the run recorded no samples");
  }

  // When each trigger fired (the run's fragmentation events name them).
  std::map<std::string, std::size_t> trigger_index;
  for (std::size_t t = 0; t < model.assembly.triggers.size(); ++t) {
    trigger_index[model.assembly.triggers[t].name] = t;
  }
  std::vector<std::pair<double, std::size_t>> firings;  // (time, trigger)
  for (const engine::Event& event : record.events) {
    if (event.kind != "fragmentation") continue;
    for (const std::string& name : event_triggers(event.detail)) {
      const auto found = trigger_index.find(name);
      if (found == trigger_index.end()) {
        throw UsageError(run_file.string() + ": event at t = " + std::to_string(event.t_s) +
                         " s names trigger '" + name + "', which the stored case does not have");
      }
      firings.emplace_back(event.t_s, found->second);
    }
  }

  // Output samples: every interval up to the end, and the final time.
  const std::size_t width = engine::body_sample_width();
  double end_s = 0.0;
  for (const engine::BodyTrack& track : record.bodies) {
    if (track.sample_count() > 0) end_s = std::max(end_s, track.rows[(track.sample_count() - 1) * width]);
  }
  std::vector<double> times;
  for (std::uint64_t k = 0; static_cast<double>(k) * spec.output.interval_s <= end_s; ++k) {
    times.push_back(static_cast<double>(k) * spec.output.interval_s);
  }
  if (times.back() < end_s) times.push_back(end_s);

  std::map<std::string, std::size_t> track_of;
  for (std::size_t i = 0; i < record.bodies.size(); ++i) track_of[record.bodies[i].name] = i;

  fs::create_directories(output);
  // The bodies are built for the first sample whatever fired (a case without triggers has an empty `fired`).
  std::vector<std::uint8_t> fired(model.assembly.triggers.size(), 0);
  std::optional<std::vector<std::uint8_t>> built_for;
  std::vector<std::size_t> group(model.components.size());
  std::vector<engine::BodyModel> bodies;  // the bodies under `built_for`
  std::vector<io::TimeSeriesEntry> entries;
  std::vector<engine::TriangleMesh> posed;
  std::vector<std::vector<double>> body_index_fields;
  std::size_t skipped = 0;
  const Pose first = pose_of(record.bodies.front(), 0);
  for (const double t_s : times) {
    for (const auto& [t_fired, trigger] : firings) {
      if (t_fired <= t_s) fired[trigger] = 1;
    }
    if (!built_for || fired != *built_for) {
      engine::partition(model.assembly, fired, group);
      bodies.clear();
      for (const std::vector<std::size_t>& members : engine::groups_of(group)) {
        bodies.push_back(engine::build_body(model, members));
      }
      built_for = fired;
    }
    // The bodies alive at t_s with their recorded rows; the frame body first found.
    std::vector<std::pair<const engine::BodyModel*, Pose>> present;
    std::vector<std::size_t> present_track;
    std::optional<std::pair<const engine::BodyModel*, Pose>> reference;
    for (const engine::BodyModel& body : bodies) {
      const auto track = track_of.find(body.name);
      if (track == track_of.end()) continue;
      const std::optional<std::size_t> row = row_at(record.bodies[track->second], t_s);
      if (!row) continue;
      present.emplace_back(&body, pose_of(record.bodies[track->second], *row));
      present_track.push_back(track->second);
      if (!earth && std::binary_search(body.components.begin(), body.components.end(), reference_component)) {
        reference = present.back();
      }
    }
    if (present.empty() || (!earth && !reference)) {
      ++skipped;
      continue;
    }
    posed.assign(present.size(), {});
    body_index_fields.assign(present.size(), {});
    std::vector<io::SurfacePiece> pieces;
    for (std::size_t p = 0; p < present.size(); ++p) {
      const auto& [body, pose] = present[p];
      posed[p].triangles = body->mesh_B.triangles;
      posed[p].vertices_m.reserve(body->mesh_B.vertices_m.size());
      const engine::Mat3 R_FB = pose.q_FB.toRotationMatrix();
      for (const engine::Vec3& v_B : body->mesh_B.vertices_m) {
        if (earth) {
          posed[p].vertices_m.push_back((pose.r_BF_F_m - first.r_BF_F_m) + R_FB * v_B);
        } else {
          // Vehicle frame as carried by the reference body: its centre of mass where it is in the vehicle.
          const auto& [ref_body, ref_pose] = *reference;
          posed[p].vertices_m.push_back(ref_body->com_in_vehicle_m +
                                        ref_pose.q_FB.conjugate() *
                                            ((pose.r_BF_F_m - ref_pose.r_BF_F_m) + R_FB * v_B));
        }
      }
      body_index_fields[p].assign(posed[p].triangles.size(), static_cast<double>(present_track[p]));
      pieces.push_back({&posed[p], {{"body_index", body_index_fields[p]}}});
    }
    char file[32];
    std::snprintf(file, sizeof file, "surfaces_%06zu.vtp", entries.size());
    io::write_surface_pieces_vtp(fs::path(output) / file, pieces);
    entries.push_back({t_s, file});
  }
  io::write_time_series_pvd(fs::path(output) / "surfaces.pvd", entries);
  std::ostringstream names;
  names << "body_index,name\n";
  for (std::size_t i = 0; i < record.bodies.size(); ++i) names << i << ',' << record.bodies[i].name << '\n';
  io::write_text_file_atomically(fs::path(output) / "bodies.csv", names.str());

  std::printf("frame     %s\n", earth
                                    ? "earth (ECEF axes, origin at the first body's centre of mass at t = 0)"
                                    : (frame + " (vehicle axes and origin, carried by that body)").c_str());
  std::printf("samples   %zu written, %zu without the frame body skipped; %zu bodies in bodies.csv\n",
              entries.size(), skipped, record.bodies.size());
  std::printf("output    %s\n", (fs::path(output) / "surfaces.pvd").c_str());
  return kExitOk;
}

}  // namespace breakup::campaign
