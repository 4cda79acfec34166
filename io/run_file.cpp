#include "io/run_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>
#include <vector>

#include "io/errors.hpp"
#include "io/hdf5.hpp"

namespace breakup::io {
namespace {

using engine::kBodySampleFields;

H5Extent field_extent(std::size_t samples, int width) {
  return H5Extent{samples, width == 1 ? 0 : static_cast<std::size_t>(width)};
}

/// The separator of the component names in /bodies/<name>/segments/components.
constexpr char kComponentSeparator = '\n';

/// /bodies/<name>/segments: one row per rigid body that recorded under the track's name.
void write_segments(const H5Group& body, const engine::BodyTrack& track) {
  const H5Group group = body.create_group(kSegmentsGroup);
  const std::size_t count = track.segments.size();
  std::vector<double> t_start(count), com(3 * count);
  std::vector<std::string> components(count);
  for (std::size_t k = 0; k < count; ++k) {
    const engine::TrackSegment& segment = track.segments[k];
    t_start[k] = segment.t_start_s;
    for (std::size_t j = 0; j < 3; ++j) com[3 * k + j] = segment.com_in_vehicle_m[j];
    for (const std::string& name : segment.components) {
      if (name.empty() || name.find(kComponentSeparator) != std::string::npos)
        throw H5Error(group.file(), group.path() + "/components",
                      "component name \"" + name + "\" is empty or holds a newline (the separator)");
      components[k] += (components[k].empty() ? "" : std::string(1, kComponentSeparator)) + name;
    }
  }
  const H5Dataset start = group.write_dataset("t_start_s", t_start, H5Extent{count, 0});
  start.write_attribute("unit", "s");
  start.write_attribute("description", "flight time of the segment's first row of the track");
  const H5Dataset centre = group.write_dataset("com_in_vehicle_m", com, H5Extent{count, 3});
  centre.write_attribute("unit", "m");
  centre.write_attribute("description",
                         "the segment body's centre of mass in the vehicle frame (the origin of its body "
                         "frame B, which has the vehicle's axes)");
  group.write_strings("components", components)
      .write_attribute("description",
                       "the case's component names the segment body holds, in case-file order, joined by "
                       "newlines");
}

void write_body(const H5Group& bodies, const engine::BodyTrack& track, const std::filesystem::path& path) {
  const std::size_t row_width = engine::body_sample_width();
  if (track.rows.size() % row_width != 0)
    throw H5Error(path.string(), "/bodies/" + track.name,
                  std::to_string(track.rows.size()) + " sample values, not a multiple of the row width " +
                      std::to_string(row_width));
  const H5Group body = bodies.create_group(track.name);
  const std::size_t samples = track.sample_count();
  std::vector<double> column;
  std::size_t offset = 0;
  for (const auto& field : kBodySampleFields) {
    const auto width = static_cast<std::size_t>(field.width);
    column.resize(samples * width);
    for (std::size_t row = 0; row < samples; ++row)
      for (std::size_t k = 0; k < width; ++k)
        column[row * width + k] = track.rows[row * row_width + offset + k];
    const H5Dataset dataset = body.write_dataset(field.name, column, field_extent(samples, field.width));
    dataset.write_attribute("unit", field.unit);
    dataset.write_attribute("description", field.description);
    offset += width;
  }
  write_segments(body, track);
}

void write_events(const H5Group& root, const std::vector<engine::Event>& events) {
  const H5Group group = root.create_group("events");
  std::vector<double> numbers(events.size());
  for (const auto& column : kEventNumberColumns) {
    for (std::size_t row = 0; row < events.size(); ++row) numbers[row] = events[row].*column.member;
    const H5Dataset dataset = group.write_dataset(column.name, numbers, H5Extent{events.size(), 0});
    dataset.write_attribute("unit", column.unit);
    dataset.write_attribute("description", column.description);
  }
  std::vector<std::string> texts(events.size());
  for (const auto& column : kEventTextColumns) {
    for (std::size_t row = 0; row < events.size(); ++row) texts[row] = events[row].*column.member;
    group.write_strings(column.name, texts).write_attribute("description", column.description);
  }
}

void write_interpenetration(const H5Group& root, const std::vector<engine::Interpenetration>& rows) {
  const H5Group group = root.create_group(kInterpenetrationGroup);
  const std::size_t count = rows.size();
  std::vector<double> numbers(count);
  for (const auto& column : kInterpenetrationNumberColumns) {
    for (std::size_t row = 0; row < count; ++row) numbers[row] = rows[row].*column.member;
    const H5Dataset dataset = group.write_dataset(column.name, numbers, H5Extent{count, 0});
    dataset.write_attribute("unit", column.unit);
    dataset.write_attribute("description", column.description);
  }
  std::vector<std::string> texts(count);
  for (const auto& column : kInterpenetrationTextColumns) {
    for (std::size_t row = 0; row < count; ++row) texts[row] = rows[row].*column.member;
    group.write_strings(column.name, texts).write_attribute("description", column.description);
  }
  std::vector<double> vertices(3 * count);
  for (std::size_t row = 0; row < count; ++row)
    for (std::size_t j = 0; j < 3; ++j) vertices[3 * row + j] = rows[row].vertex_F_m[j];
  const H5Dataset vertex = group.write_dataset(kInterpenetrationVertexColumn, vertices, H5Extent{count, 3});
  vertex.write_attribute("unit", "m");
  vertex.write_attribute("description", "the deepest vertex of body_inside, Earth-fixed (ECEF)");
}

std::string deepest_name(std::string_view column) {
  return std::string(kDeepestPrefix) + std::string(column);
}

void write_deepest(const H5Group& root, const engine::Interpenetration& deepest) {
  for (const auto& column : kInterpenetrationNumberColumns)
    root.write_attribute(deepest_name(column.name), deepest.*column.member);
  for (const auto& column : kInterpenetrationTextColumns)
    root.write_attribute(deepest_name(column.name), deepest.*column.member);
  root.write_attribute(deepest_name(kInterpenetrationVertexColumn),
                       std::span<const double>(deepest.vertex_F_m));
}

void write_content(const H5File& file, const engine::RunRecord& record, const RunFileMetadata& meta) {
  const H5Group root = file.root();
  root.write_attribute("schema_version", kRunFileSchemaVersion);
  root.write_attribute("code_version", meta.code_version);
  root.write_attribute("case_name", meta.case_name);
  root.write_attribute("case_path", meta.case_path);
  root.write_attribute("case_text", meta.case_text);
  root.write_attribute("status", engine::to_string(record.status));
  root.write_attribute("status_code", static_cast<std::int32_t>(record.status));
  root.write_attribute("message", record.message);
  root.write_attribute("wall_time_s", record.wall_time_s);
  root.write_attribute("aero_time_s", record.phase_times.aero_s);
  root.write_attribute("shadow_time_s", record.phase_times.shadow_s);
  root.write_attribute("collision_time_s", record.phase_times.collision_s);
  root.write_attribute("campaign_seed", meta.campaign_seed);
  root.write_attribute("run_id", meta.run_id);
  for (const auto& field : engine::kRunCountFields)
    root.write_attribute(field.name, record.counters.*field.member);
  for (const auto& field : engine::kRunMeasureFields)
    root.write_attribute(field.name, record.counters.*field.member);
  write_deepest(root, record.deepest);
  const H5Group bodies = root.create_group("bodies");
  for (const auto& track : record.bodies) write_body(bodies, track, file.path());
  write_events(root, record.events);
  write_interpenetration(root, record.interpenetrations);
}

/// Flushes a file's or directory's data to the storage device.
void fsync_path(const std::filesystem::path& path, int open_flags) {
  const int fd = ::open(path.c_str(), open_flags | O_CLOEXEC);
  if (fd < 0)
    throw std::filesystem::filesystem_error("open for fsync", path,
                                            std::error_code(errno, std::generic_category()));
  const int status = ::fsync(fd);
  const int fsync_errno = errno;
  ::close(fd);
  if (status != 0)
    throw std::filesystem::filesystem_error("fsync", path,
                                            std::error_code(fsync_errno, std::generic_category()));
}

/// A 1-D column of `rows` values, or [rows, 3] for `width` 3, as the table's other columns.
void require_extent(const H5Dataset& dataset, std::size_t rows, std::size_t width, std::string_view what) {
  const H5Extent found = dataset.extent();
  if (!(found == H5Extent{rows, width == 1 ? 0 : width}))
    throw H5Error(dataset.file(), dataset.path(),
                  "shape [" + std::to_string(found.rows) + "," + std::to_string(found.columns) +
                      "], expected " + std::to_string(rows) + " " + std::string(what) +
                      (width == 1 ? "" : " x 3") + " (0 = 1-D)");
}

/// /bodies/<name>/segments; a file written before segments were recorded has none (an empty list).
std::vector<engine::TrackSegment> read_segments(const H5Group& body) {
  if (!body.contains(kSegmentsGroup)) return {};
  const H5Group group = body.open_group(kSegmentsGroup);
  const H5Dataset start = group.open_dataset("t_start_s");
  const std::size_t count = start.extent().rows;
  require_extent(start, count, 1, "segments");
  const H5Dataset centre = group.open_dataset("com_in_vehicle_m");
  require_extent(centre, count, 3, "segments");
  const H5Dataset names = group.open_dataset("components");
  require_extent(names, count, 1, "segments");
  const std::vector<double> t_start = start.read_doubles();
  const std::vector<double> com = centre.read_doubles();
  const std::vector<std::string> components = names.read_strings();
  std::vector<engine::TrackSegment> segments(count);
  for (std::size_t k = 0; k < count; ++k) {
    segments[k].t_start_s = t_start[k];
    for (std::size_t j = 0; j < 3; ++j) segments[k].com_in_vehicle_m[j] = com[3 * k + j];
    std::size_t begin = 0;
    while (begin < components[k].size()) {
      const std::size_t end = std::min(components[k].find(kComponentSeparator, begin), components[k].size());
      segments[k].components.push_back(components[k].substr(begin, end - begin));
      begin = end + 1;
    }
  }
  return segments;
}

engine::BodyTrack read_body(const H5Group& bodies, const std::string& name) {
  const H5Group body = bodies.open_group(name);
  engine::BodyTrack track{name, {}, read_segments(body)};
  const std::size_t samples = body.open_dataset(kBodySampleFields.front().name).extent().rows;
  const std::size_t row_width = engine::body_sample_width();
  track.rows.resize(samples * row_width);
  std::size_t offset = 0;
  for (const auto& field : kBodySampleFields) {
    const H5Dataset dataset = body.open_dataset(field.name);
    const H5Extent expected = field_extent(samples, field.width);
    const H5Extent found = dataset.extent();
    if (!(found == expected))
      throw H5Error(dataset.file(), dataset.path(),
                    "shape [" + std::to_string(found.rows) + "," + std::to_string(found.columns) +
                        "], expected [" + std::to_string(expected.rows) + "," +
                        std::to_string(expected.columns) + "] (0 = 1-D)");
    const std::vector<double> column = dataset.read_doubles();
    const auto width = static_cast<std::size_t>(field.width);
    for (std::size_t row = 0; row < samples; ++row)
      for (std::size_t k = 0; k < width; ++k)
        track.rows[row * row_width + offset + k] = column[row * width + k];
    offset += width;
  }
  return track;
}

std::vector<engine::Event> read_events(const H5Group& root) {
  const H5Group group = root.open_group("events");
  const std::size_t count = group.open_dataset(kEventNumberColumns.front().name).extent().rows;
  std::vector<engine::Event> events(count);
  const auto require_rows = [&](const H5Dataset& dataset) {
    const H5Extent found = dataset.extent();
    if (!(found == H5Extent{count, 0}))
      throw H5Error(dataset.file(), dataset.path(),
                    "not a 1-D column of " + std::to_string(count) + " events");
  };
  for (const auto& column : kEventNumberColumns) {
    const H5Dataset dataset = group.open_dataset(column.name);
    require_rows(dataset);
    const std::vector<double> values = dataset.read_doubles();
    for (std::size_t row = 0; row < count; ++row) events[row].*column.member = values[row];
  }
  for (const auto& column : kEventTextColumns) {
    const H5Dataset dataset = group.open_dataset(column.name);
    require_rows(dataset);
    std::vector<std::string> values = dataset.read_strings();
    for (std::size_t row = 0; row < count; ++row) events[row].*column.member = std::move(values[row]);
  }
  return events;
}

/// /interpenetration; a file written before the monitor existed has none (no rows).
std::vector<engine::Interpenetration> read_interpenetration(const H5Group& root) {
  if (!root.contains(kInterpenetrationGroup)) return {};
  const H5Group group = root.open_group(kInterpenetrationGroup);
  const std::size_t count = group.open_dataset(kInterpenetrationNumberColumns.front().name).extent().rows;
  std::vector<engine::Interpenetration> rows(count);
  for (const auto& column : kInterpenetrationNumberColumns) {
    const H5Dataset dataset = group.open_dataset(column.name);
    require_extent(dataset, count, 1, "rows");
    const std::vector<double> values = dataset.read_doubles();
    for (std::size_t row = 0; row < count; ++row) rows[row].*column.member = values[row];
  }
  for (const auto& column : kInterpenetrationTextColumns) {
    const H5Dataset dataset = group.open_dataset(column.name);
    require_extent(dataset, count, 1, "rows");
    std::vector<std::string> values = dataset.read_strings();
    for (std::size_t row = 0; row < count; ++row) rows[row].*column.member = std::move(values[row]);
  }
  const H5Dataset vertex = group.open_dataset(kInterpenetrationVertexColumn);
  require_extent(vertex, count, 3, "rows");
  const std::vector<double> vertices = vertex.read_doubles();
  for (std::size_t row = 0; row < count; ++row)
    for (std::size_t j = 0; j < 3; ++j) rows[row].vertex_F_m[j] = vertices[3 * row + j];
  return rows;
}

/// The deepest_interpenetration_* root attributes; absent in a file written before them: none (zeros).
engine::Interpenetration read_deepest(const H5Group& root) {
  engine::Interpenetration deepest;
  if (!root.has_attribute(deepest_name(kInterpenetrationNumberColumns.front().name))) return deepest;
  for (const auto& column : kInterpenetrationNumberColumns)
    deepest.*column.member = root.read_attribute<double>(deepest_name(column.name));
  for (const auto& column : kInterpenetrationTextColumns)
    deepest.*column.member = root.read_attribute<std::string>(deepest_name(column.name));
  const std::string vertex_name = deepest_name(kInterpenetrationVertexColumn);
  const std::vector<double> vertex = root.read_attribute_doubles(vertex_name);
  if (vertex.size() != 3)
    throw H5Error(root.file(), "/@" + vertex_name, std::to_string(vertex.size()) + " values, expected 3");
  for (std::size_t j = 0; j < 3; ++j) deepest.vertex_F_m[j] = vertex[j];
  return deepest;
}

engine::RunRecord read_content(const std::filesystem::path& path, RunFileMetadata* meta) {
  const H5File file = H5File::open_read(path);
  const H5Group root = file.root();
  const auto version = root.read_attribute<std::int32_t>("schema_version");
  if (version != kRunFileSchemaVersion)
    throw H5Error(root.file(), "/@schema_version",
                  "schema version " + std::to_string(version) + ", this program reads version " +
                      std::to_string(kRunFileSchemaVersion));
  engine::RunRecord record;
  const auto status_code = root.read_attribute<std::int32_t>("status_code");
  record.status = static_cast<engine::RunStatus>(status_code);
  const std::string status = root.read_attribute<std::string>("status");
  if (engine::to_string(record.status) == "unknown" || engine::to_string(record.status) != status)
    throw H5Error(root.file(), "/@status_code",
                  "status code " + std::to_string(status_code) + " does not match status \"" + status + "\"");
  record.message = root.read_attribute<std::string>("message");
  record.wall_time_s = root.read_attribute<double>("wall_time_s");
  // Phase times were added within schema 2: a file written before them reads as zeros.
  const auto phase_time = [&](std::string_view name) {
    return root.has_attribute(name) ? root.read_attribute<double>(name) : 0.0;
  };
  record.phase_times.aero_s = phase_time("aero_time_s");
  record.phase_times.shadow_s = phase_time("shadow_time_s");
  record.phase_times.collision_s = phase_time("collision_time_s");
  for (const auto& field : engine::kRunCountFields) {
    record.counters.*field.member = field.added_within_schema && !root.has_attribute(field.name)
                                        ? 0
                                        : root.read_attribute<std::uint64_t>(field.name);
  }
  for (const auto& field : engine::kRunMeasureFields) {
    record.counters.*field.member = field.added_within_schema && !root.has_attribute(field.name)
                                        ? 0.0
                                        : root.read_attribute<double>(field.name);
  }
  record.deepest = read_deepest(root);
  if (meta != nullptr) {
    meta->code_version = root.read_attribute<std::string>("code_version");
    meta->case_name = root.read_attribute<std::string>("case_name");
    meta->case_path = root.read_attribute<std::string>("case_path");
    meta->case_text = root.read_attribute<std::string>("case_text");
    meta->campaign_seed = root.read_attribute<std::uint64_t>("campaign_seed");
    meta->run_id = root.read_attribute<std::int64_t>("run_id");
  }
  const H5Group bodies = root.open_group("bodies");
  for (const auto& name : bodies.child_names()) record.bodies.push_back(read_body(bodies, name));
  record.events = read_events(root);
  record.interpenetrations = read_interpenetration(root);
  return record;
}

}  // namespace

void write_run_file(const std::filesystem::path& path, const engine::RunRecord& record,
                    const RunFileMetadata& meta) {
  const std::filesystem::path directory = path.has_parent_path() ? path.parent_path() : ".";
  const std::filesystem::path temporary =
      directory / ("." + path.filename().string() + ".tmp-" + std::to_string(::getpid()));
  try {
    H5File file = H5File::create(temporary);
    write_content(file, record, meta);
    file.close();
    // The digest of what was written, stored in the file itself (and left out of the digest): resume and
    // merge recompute it, so a value changed afterwards is found.
    const std::string digest = run_file_digest(temporary);
    {
      H5File stamped = H5File::open_read_write(temporary);
      stamped.root().write_attribute(std::string(kContentDigestAttribute), digest);
      stamped.close();
    }
    fsync_path(temporary, O_RDONLY);
    std::filesystem::rename(temporary, path);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw;
  }
  fsync_path(directory, O_RDONLY | O_DIRECTORY);
}

engine::RunRecord read_run_file(const std::filesystem::path& path, RunFileMetadata* meta) {
  try {
    return read_content(path, meta);
  } catch (const H5Error& error) {
    throw InputError(error.file, 0, 0, error.object, error.reason);
  }
}

}  // namespace breakup::io
