// run.h5: bit-exact round trip, attributes, the h5py reader, atomic write, clear errors, the schema document.
#include "io/run_file.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <tuple>

#include "io/errors.hpp"
#include "io/hdf5.hpp"
#include "tests/support/support.hpp"

namespace breakup::io {
namespace {

using engine::kBodySampleFields;

/// Sample value of body `body`, row `row`, row position `column`: irrational values (every mantissa bit in
/// use) spread over eight decades, so that any lossy conversion shows in a bitwise comparison.
double sample_value(std::size_t body, std::size_t row, std::size_t column) {
  const double phase =
      0.1 * static_cast<double>(row) + 0.7 * static_cast<double>(column) + 1.3 * static_cast<double>(body);
  return std::sin(phase) * std::pow(10.0, static_cast<double>(column % 8) - 3.0);
}

engine::RunRecord synthetic_record(std::size_t samples, std::size_t events) {
  engine::RunRecord record;
  const std::size_t width = engine::body_sample_width();
  for (const std::string name : {"equipped_bay", "rebr"}) {
    engine::BodyTrack track{name, std::vector<double>(samples * width), {}};
    for (std::size_t row = 0; row < samples; ++row)
      for (std::size_t column = 0; column < width; ++column)
        track.rows[row * width + column] = sample_value(record.bodies.size(), row, column);
    record.bodies.push_back(std::move(track));
  }
  if (samples > 0) {  // values whose bits a careless conversion changes
    auto& rows = record.bodies[0].rows;
    rows[engine::body_sample_offset("mach")] = -0.0;
    rows[engine::body_sample_offset("knudsen")] = std::numeric_limits<double>::infinity();
    rows[engine::body_sample_offset("drag_N")] = std::numeric_limits<double>::quiet_NaN();
    rows[engine::body_sample_offset("temperature_K")] = std::numeric_limits<double>::denorm_min();
  }
  const std::vector<std::string> kinds{"fragmentation", "release", "demise", "fragmentation", "termination"};
  for (std::size_t k = 0; k < events; ++k) {
    record.events.push_back(engine::Event{270.0 + 10.0 * static_cast<double>(k) + 1.0 / 3.0,
                                          80.0e3 - 2.5e3 * static_cast<double>(k), kinds[k % kinds.size()],
                                          k % 2 == 0 ? "equipped_bay" : "rebr",
                                          k == 1 ? "" : "joint j" + std::to_string(k) + " fired at 73 km"});
  }
  record.status = engine::RunStatus::failed_step_size;
  record.message = "step size 1e-9 s below dt_min_s";
  record.counters = {123456,
                     789,
                     4242424242ULL,
                     18446744073709551615ULL,
                     9876543210ULL,
                     24680,
                     17,
                     68,
                     1234,
                     5678,
                     9,
                     10,
                     11,
                     12,
                     1.0 / 3.0,
                     2.5e-4,
                     0.0125,
                     4321};
  // The equipped bay's track is two rigid bodies (a split left it fewer components), the REBR's one.
  record.bodies[0].segments = {
      {0.0, {"eeb_frustum", "eeb_cap", "avionics_bay"}, {7.2, 1.0 / 3.0, -0.0}},
      {324.5 + 1.0 / 7.0, {"eeb_frustum", "avionics_bay"}, {7.1, 0.25, -1e-300}},
  };
  record.bodies[1].segments = {{324.5 + 1.0 / 7.0, {"rebr"}, {6.9, 0.0, 0.1}}};
  // The monitor's rows only with events (0 rows otherwise: the empty table is the other case).
  if (events > 0) {
    record.interpenetrations = {
        {310.0 + 1.0 / 3.0,
         "propulsion_bay",
         "equipped_bay",
         "eeb_frustum",
         6e-4,
         {4.1e6, -1.0 / 3.0, 2.5e5}},
        {310.5, "rebr", "equipped_bay", "avionics_bay", 0.0125, {4.1e6 + 0.5, 1e-3, std::sqrt(2.0)}},
        {311.0, "propulsion_bay", "equipped_bay", "eeb_frustum", 1e-3, {-0.0, 0.0, 1.0}},
    };
    record.deepest = record.interpenetrations[1];
  }
  record.wall_time_s = 0.1 + 0.2;
  record.phase_times = {0.01, 1.0 / 7.0, 0.25};
  return record;
}

RunFileMetadata synthetic_metadata() {
  RunFileMetadata meta;
  meta.case_name = "sphere";
  meta.case_path = "configs/examples/sphere.toml";
  meta.case_text =
      "name = \"sphere\"\n# density ρ in kg/m³, tabs\tand \"quotes\"\n\n[output]\ninterval_s = 0.5\n";
  meta.code_version = "0.1.0+3f2a9c1";
  meta.campaign_seed = 20121003;
  meta.run_id = 57;
  return meta;
}

std::vector<std::uint64_t> bits(const std::vector<double>& values) {
  std::vector<std::uint64_t> out;
  for (double value : values) out.push_back(std::bit_cast<std::uint64_t>(value));
  return out;
}

std::vector<std::string> directory_entries(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    names.push_back(entry.path().filename().string());
  return names;
}

/// Shortest decimal text that converts back to the same double.
std::string exact_text(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

class RunFileRoundTrip : public ::testing::TestWithParam<std::tuple<std::size_t, std::size_t>> {};

// Oracle: what was written. The file stores IEEE float64 little-endian, the in-memory type on x86-64, so the
// round trip must be the identity on bits (including -0, inf, NaN and subnormals).
TEST_P(RunFileRoundTrip, IsBitExact) {
  const auto [samples, event_count] = GetParam();
  const auto dir = test::fresh_temp_dir("run_file");
  const auto path = dir / "run.h5";
  const engine::RunRecord written = synthetic_record(samples, event_count);
  const RunFileMetadata meta_written = synthetic_metadata();
  write_run_file(path, written, meta_written);
  EXPECT_EQ(directory_entries(dir), std::vector<std::string>{"run.h5"});

  RunFileMetadata meta;
  const engine::RunRecord read = read_run_file(path, &meta);
  ASSERT_EQ(read.bodies.size(), written.bodies.size());
  for (std::size_t b = 0; b < written.bodies.size(); ++b) {
    EXPECT_EQ(read.bodies[b].name, written.bodies[b].name);
    EXPECT_EQ(read.bodies[b].sample_count(), samples);
    EXPECT_EQ(bits(read.bodies[b].rows), bits(written.bodies[b].rows));
  }
  ASSERT_EQ(read.events.size(), event_count);
  for (std::size_t k = 0; k < event_count; ++k) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(read.events[k].t_s),
              std::bit_cast<std::uint64_t>(written.events[k].t_s));
    EXPECT_EQ(std::bit_cast<std::uint64_t>(read.events[k].altitude_m),
              std::bit_cast<std::uint64_t>(written.events[k].altitude_m));
    EXPECT_EQ(read.events[k].kind, written.events[k].kind);
    EXPECT_EQ(read.events[k].body, written.events[k].body);
    EXPECT_EQ(read.events[k].detail, written.events[k].detail);
  }
  for (std::size_t b = 0; b < written.bodies.size(); ++b) {
    const auto& segments = written.bodies[b].segments;
    ASSERT_EQ(read.bodies[b].segments.size(), segments.size());
    for (std::size_t k = 0; k < segments.size(); ++k) {
      EXPECT_EQ(std::bit_cast<std::uint64_t>(read.bodies[b].segments[k].t_start_s),
                std::bit_cast<std::uint64_t>(segments[k].t_start_s));
      EXPECT_EQ(read.bodies[b].segments[k].components, segments[k].components);
      for (std::size_t j = 0; j < 3; ++j)
        EXPECT_EQ(std::bit_cast<std::uint64_t>(read.bodies[b].segments[k].com_in_vehicle_m[j]),
                  std::bit_cast<std::uint64_t>(segments[k].com_in_vehicle_m[j]));
    }
  }
  const auto expect_same = [](const engine::Interpenetration& got, const engine::Interpenetration& want) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(got.t_s), std::bit_cast<std::uint64_t>(want.t_s));
    EXPECT_EQ(got.body_inside, want.body_inside);
    EXPECT_EQ(got.body_solid, want.body_solid);
    EXPECT_EQ(got.component_solid, want.component_solid);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(got.depth_m), std::bit_cast<std::uint64_t>(want.depth_m));
    for (std::size_t j = 0; j < 3; ++j)
      EXPECT_EQ(std::bit_cast<std::uint64_t>(got.vertex_F_m[j]),
                std::bit_cast<std::uint64_t>(want.vertex_F_m[j]));
  };
  ASSERT_EQ(read.interpenetrations.size(), written.interpenetrations.size());
  for (std::size_t k = 0; k < written.interpenetrations.size(); ++k)
    expect_same(read.interpenetrations[k], written.interpenetrations[k]);
  expect_same(read.deepest, written.deepest);
  EXPECT_EQ(read.status, written.status);
  EXPECT_EQ(read.message, written.message);
  for (const auto& field : engine::kRunCountFields)
    EXPECT_EQ(read.counters.*field.member, written.counters.*field.member) << field.name;
  for (const auto& field : engine::kRunMeasureFields)
    EXPECT_EQ(std::bit_cast<std::uint64_t>(read.counters.*field.member),
              std::bit_cast<std::uint64_t>(written.counters.*field.member))
        << field.name;
  EXPECT_EQ(std::bit_cast<std::uint64_t>(read.wall_time_s),
            std::bit_cast<std::uint64_t>(written.wall_time_s));
  EXPECT_EQ(read.phase_times.aero_s, written.phase_times.aero_s);
  EXPECT_EQ(read.phase_times.shadow_s, written.phase_times.shadow_s);
  EXPECT_EQ(read.phase_times.collision_s, written.phase_times.collision_s);
  EXPECT_EQ(meta.case_name, meta_written.case_name);
  EXPECT_EQ(meta.case_path, meta_written.case_path);
  EXPECT_EQ(meta.case_text, meta_written.case_text);
  EXPECT_EQ(meta.code_version, meta_written.code_version);
  EXPECT_EQ(meta.campaign_seed, meta_written.campaign_seed);
  EXPECT_EQ(meta.run_id, meta_written.run_id);
}

INSTANTIATE_TEST_SUITE_P(SamplesAndEvents, RunFileRoundTrip,
                         ::testing::Combine(::testing::Values(std::size_t{0}, std::size_t{1000}),
                                            ::testing::Values(std::size_t{0}, std::size_t{5})));

// Oracle: the layout of docs/output.md (root attributes with their HDF5 types; one dataset per field of
// engine::kBodySampleFields with its unit and description).
TEST(RunFile, StoresAttributesAndFieldLayout) {
  const auto path = test::fresh_temp_dir("run_file") / "run.h5";
  write_run_file(path, synthetic_record(1000, 5), synthetic_metadata());
  const H5File file = H5File::open_read(path);
  const H5Group root = file.root();
  EXPECT_EQ(root.read_attribute<std::int32_t>("schema_version"), 4);
  EXPECT_EQ(root.read_attribute<std::string>("status"), "failed_step_size");
  EXPECT_EQ(root.read_attribute<std::int32_t>("status_code"), 2);
  EXPECT_EQ(root.read_attribute<std::string>("code_version"), "0.1.0+3f2a9c1");
  EXPECT_EQ(root.read_attribute<std::uint64_t>("campaign_seed"), 20121003u);
  EXPECT_EQ(root.read_attribute<std::int64_t>("run_id"), 57);
  EXPECT_EQ(root.read_attribute<std::uint64_t>("shadow_rays"), 18446744073709551615ULL);
  EXPECT_EQ(root.read_attribute<double>("wall_time_s"), 0.1 + 0.2);
  EXPECT_EQ(root.read_attribute<double>("shadow_time_s"), 1.0 / 7.0);
  EXPECT_EQ(root.read_attribute<double>("max_interpenetration_m"), 0.0125);
  EXPECT_EQ(root.read_attribute<std::uint64_t>("interpenetration_checks"), 4321u);
  EXPECT_EQ(root.read_attribute<double>("deepest_interpenetration_t_s"), 310.5);
  EXPECT_EQ(root.read_attribute<std::string>("deepest_interpenetration_body_inside"), "rebr");
  EXPECT_EQ(root.read_attribute<std::string>("deepest_interpenetration_body_solid"), "equipped_bay");
  EXPECT_EQ(root.read_attribute<std::string>("deepest_interpenetration_component_solid"), "avionics_bay");
  EXPECT_EQ(root.read_attribute<double>("deepest_interpenetration_depth_m"), 0.0125);
  EXPECT_EQ(root.read_attribute_doubles("deepest_interpenetration_vertex_F_m"),
            (std::vector<double>{4.1e6 + 0.5, 1e-3, std::sqrt(2.0)}));
  EXPECT_EQ(root.child_names(), (std::vector<std::string>{"bodies", "events", "interpenetration"}));
  const H5Group table = root.open_group("interpenetration");
  EXPECT_EQ(table.child_names(), (std::vector<std::string>{"t_s", "depth_m", "body_inside", "body_solid",
                                                           "component_solid", "vertex_F_m"}));
  EXPECT_EQ(table.open_dataset("vertex_F_m").extent(), (H5Extent{3, 3}));
  EXPECT_EQ(table.open_dataset("depth_m").read_doubles(), (std::vector<double>{6e-4, 0.0125, 1e-3}));
  EXPECT_EQ(table.open_dataset("body_inside").read_strings(),
            (std::vector<std::string>{"propulsion_bay", "rebr", "propulsion_bay"}));
  const H5Group segments = root.open_group("bodies").open_group("equipped_bay").open_group("segments");
  EXPECT_EQ(segments.child_names(),
            (std::vector<std::string>{"t_start_s", "com_in_vehicle_m", "components"}));
  EXPECT_EQ(segments.open_dataset("components").read_strings(),
            (std::vector<std::string>{"eeb_frustum\neeb_cap\navionics_bay", "eeb_frustum\navionics_bay"}));
  EXPECT_EQ(segments.open_dataset("com_in_vehicle_m").extent(), (H5Extent{2, 3}));
  EXPECT_EQ(segments.open_dataset("t_start_s").read_attribute<std::string>("unit"), "s");
  EXPECT_EQ(segments.open_dataset("com_in_vehicle_m").read_attribute<std::string>("unit"), "m");

  const H5Group bodies = root.open_group("bodies");
  EXPECT_EQ(bodies.child_names(), (std::vector<std::string>{"equipped_bay", "rebr"}));
  const H5Group body = bodies.open_group("rebr");
  std::vector<std::string> expected_names;
  for (const auto& field : kBodySampleFields) {
    expected_names.emplace_back(field.name);
    const H5Dataset dataset = body.open_dataset(field.name);
    EXPECT_EQ(dataset.extent(),
              (H5Extent{1000, field.width == 1 ? 0u : static_cast<std::size_t>(field.width)}))
        << field.name;
    EXPECT_EQ(dataset.read_attribute<std::string>("unit"), field.unit);
    EXPECT_EQ(dataset.read_attribute<std::string>("description"), field.description);
  }
  expected_names.emplace_back("segments");
  EXPECT_EQ(body.child_names(), expected_names);

  // Fixed-length strings sized longest + 1: the longest detail is "joint j0 fired at 73 km" (23 characters).
  const H5Group events = root.open_group("events");
  const H5Dataset detail = events.open_dataset("detail");
  EXPECT_EQ(detail.extent(), (H5Extent{5, 0}));
  const H5Type type(H5Dget_type(detail.id()));
  EXPECT_EQ(H5Tget_size(type.id()), 24u);
  EXPECT_EQ(H5Tis_variable_str(type.id()), 0);
}

// Oracle: tests/io/read_run_file.py reads the file with h5py + numpy only and checks it against the
// expectations passed here, all derived from kBodySampleFields and the synthetic record.
TEST(RunFile, ReadableByH5py) {
  const auto path = test::fresh_temp_dir("run_file") / "run.h5";
  const engine::RunRecord record = synthetic_record(1000, 5);
  write_run_file(path, record, synthetic_metadata());

  std::ostringstream command;
  command << "/usr/bin/python3 " << (test::source_dir() / "tests/io/read_run_file.py") << " " << path
          << " --compress-min-bytes " << kH5CompressMinBytes << " --deflate-level " << kH5DeflateLevel
          << " --schema-version " << kRunFileSchemaVersion << " --events " << record.events.size();
  for (const auto& body : record.bodies) command << " --body " << body.name << ":" << body.sample_count();
  for (const auto& field : kBodySampleFields)
    command << " --field " << field.name << ":" << field.width << ":" << field.unit;
  for (const auto& column : kEventNumberColumns)
    command << " --event-column " << column.name << ":" << column.unit;
  for (const auto& column : kEventTextColumns) command << " --event-column " << column.name << ":-";
  command << " --interpenetration " << record.interpenetrations.size();
  for (const auto& body : record.bodies)
    command << " --segments " << body.name << ":" << body.segments.size();
  const std::size_t width = engine::body_sample_width();
  for (const auto& [field, row, k] : {std::tuple{"altitude_m", 0, 0},
                                      {"r_BF_F_m", 999, 2},
                                      {"q_FB_wxyz", 500, 3},
                                      {"mass_kg", 123, 0},
                                      {"shadowed_fraction", 999, 0}}) {
    const std::size_t index = static_cast<std::size_t>(row) * width + engine::body_sample_offset(field) + k;
    command << " --value bodies/rebr/" << field << ":" << row << ":" << k << "="
            << exact_text(record.bodies[1].rows[index]);
  }
  command << " --value events/t_s:4:0=" << exact_text(record.events[4].t_s)
          << " --value events/kind:2:0=demise"
          << " --value events/detail:1:0= --attr case_name=sphere --attr status=failed_step_size"
          << " --attr status_code=2 --attr run_id=57 --attr wall_time_s=" << exact_text(record.wall_time_s)
          << " --attr shadow_rays=18446744073709551615"
          << " --value interpenetration/depth_m:1:0=0.0125 --value interpenetration/vertex_F_m:1:2="
          << exact_text(std::sqrt(2.0)) << " --value interpenetration/component_solid:0:0=eeb_frustum"
          << " --value bodies/equipped_bay/segments/t_start_s:1:0=" << exact_text(324.5 + 1.0 / 7.0)
          << " --value bodies/equipped_bay/segments/com_in_vehicle_m:0:1=" << exact_text(1.0 / 3.0)
          << " --component-list equipped_bay:1=eeb_frustum,avionics_bay --component-list rebr:0=rebr"
          << " --attr deepest_interpenetration_body_inside=rebr --attr deepest_interpenetration_t_s=310.5"
          << " --attr max_interpenetration_m=0.0125";
  std::string output;
  const int exit_code = test::run_command(command.str(), output);
  EXPECT_EQ(exit_code, 0) << command.str() << "\n" << output;
  EXPECT_NE(output.find("OK"), std::string::npos) << output;
}

// Oracle: the atomicity contract of write_run_file (reference campaign.md §B5): a writer that fails midway,
// here on the second body's invalid HDF5 name after the first body was written, leaves neither run.h5 nor its
// temporary.
TEST(RunFile, FailedWriteLeavesNoFile) {
  for (const std::string bad_name : {"", "a/b", "."}) {
    const auto dir = test::fresh_temp_dir("run_file");
    engine::RunRecord record = synthetic_record(10, 2);
    record.bodies[1].name = bad_name;
    try {
      write_run_file(dir / "run.h5", record, synthetic_metadata());
      ADD_FAILURE() << "no exception for body name \"" << bad_name << "\"";
    } catch (const H5Error& error) {
      EXPECT_NE(error.reason.find("invalid name \"" + bad_name + "\""), std::string::npos) << error.what();
      EXPECT_NE(error.file.find(".run.h5.tmp-"), std::string::npos) << error.what();
    }
    EXPECT_TRUE(directory_entries(dir).empty()) << "body name \"" << bad_name << "\"";
  }
}

TEST(RunFile, OverwritesAnExistingFileAtomically) {
  const auto path = test::fresh_temp_dir("run_file") / "run.h5";
  write_run_file(path, synthetic_record(10, 5), synthetic_metadata());
  write_run_file(path, synthetic_record(20, 0), synthetic_metadata());
  EXPECT_EQ(read_run_file(path).bodies[0].sample_count(), 20u);
  EXPECT_EQ(directory_entries(path.parent_path()), std::vector<std::string>{"run.h5"});
}

// Oracle: HDF5's superblock check reports "truncated file" when the end-of-file address stored in the
// superblock lies beyond the real end of the file (reference campaign.md §B5 quotes this message).
TEST(RunFile, TruncatedFileIsAnInputErrorNamingTheFile) {
  const auto dir = test::fresh_temp_dir("run_file");
  write_run_file(dir / "whole.h5", synthetic_record(1000, 5), synthetic_metadata());
  std::ifstream in(dir / "whole.h5", std::ios::binary);
  std::string head(100, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  const auto truncated = test::write_file(dir / "run.h5", head);
  try {
    read_run_file(truncated);
    FAIL() << "no exception for a truncated file";
  } catch (const InputError& error) {
    EXPECT_EQ(error.file, truncated.string());
    EXPECT_NE(error.message.find("truncated file"), std::string::npos) << error.what();
    EXPECT_EQ(std::string(error.what()).rfind(truncated.string() + ": ", 0), 0u) << error.what();
  }
}

TEST(RunFile, MissingFileIsAnInputError) {
  const auto path = test::fresh_temp_dir("run_file") / "run.h5";
  try {
    read_run_file(path);
    FAIL() << "no exception for a missing file";
  } catch (const InputError& error) {
    EXPECT_EQ(error.file, path.string());
    EXPECT_EQ(error.message, "no such file");
  }
}

TEST(RunFile, OtherSchemaVersionIsAnInputError) {
  const auto path = test::fresh_temp_dir("run_file") / "run.h5";
  write_run_file(path, synthetic_record(10, 1), synthetic_metadata());
  {
    const H5File file = H5File::open_read_write(path);
    file.root().write_attribute("schema_version", std::int32_t{1});
  }
  try {
    read_run_file(path);
    FAIL() << "no exception for schema version 1";
  } catch (const InputError& error) {
    EXPECT_EQ(error.file, path.string());
    EXPECT_EQ(error.key, "/@schema_version");
    EXPECT_EQ(error.message, "schema version 1, this program reads version 4");
  }
}

TEST(RunFile, MissingDatasetIsAnInputError) {
  const auto path = test::fresh_temp_dir("run_file") / "run.h5";
  write_run_file(path, synthetic_record(10, 1), synthetic_metadata());
  {
    const H5File file = H5File::open_read_write(path);
    file.root().open_group("bodies").open_group("rebr").remove("mach");
  }
  try {
    read_run_file(path);
    FAIL() << "no exception for a missing dataset";
  } catch (const InputError& error) {
    EXPECT_EQ(error.file, path.string());
    EXPECT_EQ(error.key, "/bodies/rebr/mach");
    EXPECT_EQ(error.message, "missing dataset");
  }
}

// Oracle: docs/output.md, "added within schema 2": a file written before the interpenetration monitor and the
// track segments (no /interpenetration, no segments groups, no max_interpenetration_m,
// interpenetration_checks or deepest_interpenetration_* attributes) reads with none of them (zeros, empty).
TEST(RunFile, FileWithoutTheMonitorOrSegmentsStillReads) {
  const auto path = test::fresh_temp_dir("run_file") / "run.h5";
  const engine::RunRecord written = synthetic_record(10, 2);
  write_run_file(path, written, synthetic_metadata());
  {
    const H5File file = H5File::open_read_write(path);
    const H5Group root = file.root();
    root.remove("interpenetration");
    for (const std::string body : {"equipped_bay", "rebr"})
      root.open_group("bodies").open_group(body).remove("segments");
    for (const std::string name :
         {"max_interpenetration_m", "interpenetration_checks", "deepest_interpenetration_t_s",
          "deepest_interpenetration_depth_m", "deepest_interpenetration_body_inside",
          "deepest_interpenetration_body_solid", "deepest_interpenetration_component_solid",
          "deepest_interpenetration_vertex_F_m"})
      ASSERT_GE(H5Adelete(root.id(), name.c_str()), 0) << name;
  }
  const engine::RunRecord read = read_run_file(path);
  EXPECT_TRUE(read.interpenetrations.empty());
  EXPECT_EQ(read.deepest.depth_m, 0.0);
  EXPECT_EQ(read.deepest.t_s, 0.0);
  EXPECT_EQ(read.deepest.body_inside, "");
  EXPECT_EQ(read.counters.max_interpenetration_m, 0.0);
  EXPECT_EQ(read.counters.interpenetration_checks, 0u);
  EXPECT_EQ(read.counters.max_penetration_m, 2.5e-4);  // the rest as written
  ASSERT_EQ(read.bodies.size(), 2u);
  EXPECT_TRUE(read.bodies[0].segments.empty());
  EXPECT_EQ(read.bodies[0].sample_count(), 10u);
  EXPECT_EQ(read.events.size(), 2u);
}

// Oracle: docs/output.md: /interpenetration is written with 0 rows when the monitor found nothing, and a
// track without segments gets an empty segments group, so readers need no special case.
TEST(RunFile, EmptyTablesAreWrittenWithZeroRows) {
  const auto path = test::fresh_temp_dir("run_file") / "run.h5";
  engine::RunRecord record = synthetic_record(4, 0);
  record.bodies[1].segments.clear();
  write_run_file(path, record, synthetic_metadata());
  {
    const H5File file = H5File::open_read(path);
    const H5Group table = file.root().open_group("interpenetration");
    EXPECT_EQ(table.open_dataset("t_s").extent(), (H5Extent{0, 0}));
    EXPECT_EQ(table.open_dataset("body_solid").extent(), (H5Extent{0, 0}));
    EXPECT_EQ(table.open_dataset("vertex_F_m").extent(), (H5Extent{0, 3}));
    EXPECT_EQ(file.root().read_attribute<std::string>("deepest_interpenetration_body_inside"), "");
    EXPECT_EQ(file.root().read_attribute_doubles("deepest_interpenetration_vertex_F_m"),
              (std::vector<double>{0.0, 0.0, 0.0}));
    const H5Group segments = file.root().open_group("bodies").open_group("rebr").open_group("segments");
    EXPECT_EQ(segments.open_dataset("com_in_vehicle_m").extent(), (H5Extent{0, 3}));
    EXPECT_EQ(segments.open_dataset("components").extent(), (H5Extent{0, 0}));
  }
  const engine::RunRecord read = read_run_file(path);
  EXPECT_TRUE(read.interpenetrations.empty());
  EXPECT_TRUE(read.bodies[1].segments.empty());
  EXPECT_EQ(read.bodies[0].segments.size(), 2u);
}

// Oracle: engine::RunStatus::failed_interpenetration = 4 (engine/record.hpp); a segment with no components
// stays empty (not one empty name); a component name holding the separator is refused, not garbled.
TEST(RunFile, InterpenetrationStatusAndSegmentEdgeCases) {
  const auto dir = test::fresh_temp_dir("run_file");
  engine::RunRecord record = synthetic_record(2, 1);
  record.status = engine::RunStatus::failed_interpenetration;
  record.message = "bodies propulsion_bay and equipped_bay are inside each other";
  record.bodies[1].segments.push_back({1.0, {}, {0.0, 0.0, 0.0}});
  write_run_file(dir / "run.h5", record, synthetic_metadata());
  {
    const H5File file = H5File::open_read(dir / "run.h5");
    EXPECT_EQ(file.root().read_attribute<std::int32_t>("status_code"), 4);
    EXPECT_EQ(file.root().read_attribute<std::string>("status"), "failed_interpenetration");
  }
  const engine::RunRecord read = read_run_file(dir / "run.h5");
  EXPECT_EQ(read.status, engine::RunStatus::failed_interpenetration);
  ASSERT_EQ(read.bodies[1].segments.size(), 2u);
  EXPECT_TRUE(read.bodies[1].segments[1].components.empty());

  record.bodies[0].segments[0].components[1] = "two\nlines";
  try {
    write_run_file(dir / "bad.h5", record, synthetic_metadata());
    ADD_FAILURE() << "no exception for a component name with a newline";
  } catch (const H5Error& error) {
    EXPECT_NE(error.reason.find("holds a newline"), std::string::npos) << error.what();
    EXPECT_EQ(error.object, "/bodies/equipped_bay/segments/components");
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.h5"));
}

// Oracle: docs/output.md "Content digest": the provenance attributes listed there do not enter the digest;
// every other value does, down to one bit of one sample, a unit string and the order of two rows.
TEST(RunFileDigest, CoversResultsButNotProvenance) {
  const auto dir = test::fresh_temp_dir("run_digest");
  const engine::RunRecord record = synthetic_record(50, 3);
  const RunFileMetadata meta = synthetic_metadata();
  write_run_file(dir / "a.h5", record, meta);
  const std::string digest = run_file_digest(dir / "a.h5");
  EXPECT_EQ(digest.size(), 64u);
  EXPECT_EQ(digest.find_first_not_of("0123456789abcdef"), std::string::npos) << digest;
  EXPECT_EQ(run_file_digest(dir / "a.h5"), digest);

  engine::RunRecord timed = record;
  timed.wall_time_s = 99.0;
  timed.phase_times = {1.0, 2.0, 3.0};
  RunFileMetadata moved = meta;
  moved.code_version = "0.1.0+0123456789ab-dirty";
  moved.case_path = "/elsewhere/sphere.toml";
  write_run_file(dir / "b.h5", timed, moved);
  EXPECT_EQ(run_file_digest(dir / "b.h5"), digest) << "provenance entered the digest";

  const auto digest_of = [&](const engine::RunRecord& changed, const RunFileMetadata& changed_meta) {
    write_run_file(dir / "c.h5", changed, changed_meta);
    return run_file_digest(dir / "c.h5");
  };
  engine::RunRecord one_bit = record;
  one_bit.bodies[1].rows[17] = std::nextafter(one_bit.bodies[1].rows[17], 1e300);
  EXPECT_NE(digest_of(one_bit, meta), digest) << "a sample's last bit";
  engine::RunRecord swapped = record;
  std::swap(swapped.interpenetrations[0], swapped.interpenetrations[2]);
  EXPECT_NE(digest_of(swapped, meta), digest) << "the order of two rows";
  engine::RunRecord segment = record;
  segment.bodies[0].segments[1].components.pop_back();
  EXPECT_NE(digest_of(segment, meta), digest) << "a segment's components";
  engine::RunRecord counted = record;
  ++counted.counters.interpenetration_checks;
  EXPECT_NE(digest_of(counted, meta), digest) << "a counter";
  RunFileMetadata other_case = meta;
  other_case.case_text += " ";
  EXPECT_NE(digest_of(record, other_case), digest) << "the case text";
  RunFileMetadata other_run = meta;
  other_run.run_id = 58;
  EXPECT_NE(digest_of(record, other_run), digest) << "the run id";
  {
    write_run_file(dir / "c.h5", record, meta);
    const H5File file = H5File::open_read_write(dir / "c.h5");
    file.root().open_group("events").open_dataset("t_s").write_attribute("unit", std::string_view("min"));
  }
  EXPECT_NE(run_file_digest(dir / "c.h5"), digest) << "a dataset's unit attribute";
  EXPECT_THROW(run_file_digest(dir / "missing.h5"), InputError);
}

// ---- the HDF5 seam itself
// ----------------------------------------------------------------------------------------

// Oracle: the values written; integers are stored in the same-width standard types, so the extremes survive.
TEST(H5Seam, IntegerDatasetsRoundTripWithTheirExtremes) {
  const auto path = test::fresh_temp_dir("run_file") / "integers.h5";
  const std::vector<std::int64_t> wide{std::numeric_limits<std::int64_t>::min(), -1, 0, 1,
                                       std::numeric_limits<std::int64_t>::max(), 42};
  std::vector<std::int32_t> narrow(3 * 4000);  // [4000,3] = 48000 bytes: chunked and compressed
  for (std::size_t i = 0; i < narrow.size(); ++i) narrow[i] = static_cast<std::int32_t>(i * 2654435761u);
  H5File written = H5File::create(path);
  {
    const H5Group root = written.root();
    root.write_dataset("wide", wide, H5Extent{2, 3});
    root.write_dataset("narrow", narrow, H5Extent{4000, 3});
    EXPECT_THROW(written.close(), H5Error);  // the file-close degree is "semi": open objects are an error
  }
  written.close();
  const H5File file = H5File::open_read(path);
  const H5Group root = file.root();
  EXPECT_EQ(root.open_dataset("wide").extent(), (H5Extent{2, 3}));
  EXPECT_EQ(root.open_dataset("wide").read_int64(), wide);
  EXPECT_EQ(root.open_dataset("narrow").read_int32(), narrow);
}

TEST(H5Seam, ErrorsNameTheFileAndTheObject) {
  const auto path = test::fresh_temp_dir("run_file") / "names.h5";
  H5File file = H5File::create(path);
  const H5Group group = file.root().create_group("g");
  group.write_strings("words", {"a", "bc"});
  try {
    group.open_dataset("words").read_doubles();
    FAIL() << "no exception reading strings as doubles";
  } catch (const H5Error& error) {
    EXPECT_EQ(error.what(), path.string() + ":/g/words: dataset of another type class");
  }
  EXPECT_THROW(group.write_dataset("values", std::vector<double>(5), H5Extent{2, 3}), H5Error);
  try {
    group.create_group("g2").write_attribute("unit", std::string_view("m"));
    group.open_group("g2").read_attribute<double>("unit");
    FAIL() << "no exception reading a string attribute as a double";
  } catch (const H5Error& error) {
    EXPECT_EQ(error.object, "/g/g2@unit");
  }
}

// ---- docs/output.md against the code
// ------------------------------------------------------------------------------

/// Cells of the table rows ("| `name` | ... |") in the section of docs/output.md whose heading starts with
/// `heading`, backticks and surrounding blanks removed.
std::vector<std::vector<std::string>> doc_table(const std::string& heading) {
  std::ifstream in(test::source_dir() / "docs/output.md");
  EXPECT_TRUE(in) << "docs/output.md missing";
  std::vector<std::vector<std::string>> rows;
  bool inside = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("## ", 0) == 0) inside = line.rfind("## " + heading, 0) == 0;
    if (!inside || line.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    std::string cell;
    for (std::size_t i = 1; i < line.size(); ++i) {  // a Markdown "\|" is a bar inside a cell
      if (line[i] == '\\' && i + 1 < line.size() && line[i + 1] == '|') {
        cell += line[++i];
        continue;
      }
      if (line[i] != '|') {
        if (line[i] != '`') cell += line[i];
        continue;
      }
      const auto first = cell.find_first_not_of(' ');
      const auto last = cell.find_last_not_of(' ');
      cells.push_back(first == std::string::npos ? "" : cell.substr(first, last - first + 1));
      cell.clear();
    }
    rows.push_back(cells);
  }
  return rows;
}

TEST(RunFileDocs, BodyTableIsTheFieldList) {
  const auto rows = doc_table("Body datasets");
  ASSERT_EQ(rows.size(), kBodySampleFields.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& field = kBodySampleFields[i];
    ASSERT_EQ(rows[i].size(), 4u);
    EXPECT_EQ(rows[i][0], field.name);
    EXPECT_EQ(rows[i][1], field.width == 1 ? "[n]" : "[n," + std::to_string(field.width) + "]") << field.name;
    EXPECT_EQ(rows[i][2], field.unit) << field.name;
    EXPECT_EQ(rows[i][3], field.description) << field.name;
  }
}

TEST(RunFileDocs, AttributeAndEventTablesMatchAWrittenFile) {
  const auto path = test::fresh_temp_dir("run_file") / "run.h5";
  write_run_file(path, synthetic_record(3, 2), synthetic_metadata());
  const H5File file = H5File::open_read(path);
  const H5Group root = file.root();

  std::vector<std::string> documented;
  const auto attribute_rows = doc_table("Root attributes");
  for (const auto& row : attribute_rows) documented.push_back(row.at(0));
  EXPECT_EQ(documented, root.attribute_names());
  // The counters' rows: type and meaning as in engine/record.hpp.
  const auto row_of = [&](std::string_view name) {
    const auto row = std::find_if(attribute_rows.begin(), attribute_rows.end(),
                                  [&](const auto& cells) { return cells.at(0) == name; });
    return row == attribute_rows.end() ? std::vector<std::string>{} : *row;
  };
  for (const auto& field : engine::kRunCountFields) {
    const auto row = row_of(field.name);
    ASSERT_EQ(row.size(), 3u) << field.name;
    EXPECT_EQ(row[1], "uint64") << field.name;
    EXPECT_EQ(row[2], field.description) << field.name;
  }
  for (const auto& field : engine::kRunMeasureFields) {
    const auto row = row_of(field.name);
    ASSERT_EQ(row.size(), 3u) << field.name;
    EXPECT_EQ(row[1], "float64") << field.name;
    EXPECT_EQ(row[2], field.description) << field.name;
  }

  for (const std::string_view name : {"deepest_interpenetration_t_s", "deepest_interpenetration_depth_m"})
    EXPECT_EQ(row_of(name).at(1), "float64") << name;
  EXPECT_EQ(row_of("deepest_interpenetration_vertex_F_m").at(1), "float64 [3]");

  // The column tables: names in file order, units ("-" for strings) and descriptions as in the file.
  const auto expect_table = [](const std::string& heading, const H5Group& group) {
    const auto rows = doc_table(heading);
    std::vector<std::string> names;
    for (const auto& row : rows) names.push_back(row.at(0));
    EXPECT_EQ(names, group.child_names()) << heading;
    for (const auto& row : rows) {
      const H5Dataset dataset = group.open_dataset(row.at(0));
      EXPECT_EQ(row.at(2), dataset.has_attribute("unit") ? dataset.read_attribute<std::string>("unit") : "-");
      EXPECT_EQ(row.at(3), dataset.read_attribute<std::string>("description"));
    }
  };
  expect_table("Track segments", root.open_group("bodies").open_group("equipped_bay").open_group("segments"));
  expect_table("Interpenetration", root.open_group("interpenetration"));
  expect_table("Events", root.open_group("events"));
}

}  // namespace
}  // namespace breakup::io
