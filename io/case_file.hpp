#pragma once
// The case file: one deterministic run described in TOML, parsed once into engine::CaseSpec (SI units,
// radians). Keys and units are documented in docs/config.md.
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/spec.hpp"

namespace breakup::io {

/// [1] the most samples per body a case may ask for (termination.time_s / output.interval_s): a run holds
/// every body's time series in memory until it writes the run file.
inline constexpr double kMaxSamplesPerBody = 1e6;

/// One value replaced (or added) before the case is validated, e.g. by a campaign sample.
struct CaseOverride {
  /// Case-file key path, in the file's units: "initial.altitude_km", "initial.attitude.quaternion_wxyz".
  /// [[component]], [[joint]] and [[body_name]] elements are addressed by their name, [[release]] elements
  /// by their component: "joint.propulsion_bay.trigger.altitude_km", "release.rebr.trigger.altitude_km".
  std::string key_path;
  std::vector<double> values;  ///< one number, or the elements of an array value
};

/// While alive, on this thread, the case and campaign readers (load_case, load_campaign, parse_campaign,
/// case_dependencies) read `copies[path]` wherever a file resolves to `path` (absolute, lexically normal):
/// how a campaign directory reads its snapshot of inputs that its case or campaign names by absolute path
/// (io::SnapshotReads). Scopes nest; the innermost one applies.
class InputRedirect {
 public:
  explicit InputRedirect(std::map<std::filesystem::path, std::filesystem::path> copies);
  ~InputRedirect();
  InputRedirect(const InputRedirect&) = delete;
  InputRedirect& operator=(const InputRedirect&) = delete;

  /// The copy of `path` under the innermost live redirect, else `path`.
  static std::filesystem::path apply(const std::filesystem::path& path);

 private:
  std::map<std::filesystem::path, std::filesystem::path> copies_;
  const InputRedirect* outer_ = nullptr;
};

/// Reads and validates a case file, its material library, component meshes and tables. Any bad input
/// throws InputError naming file:line:column and the key path; nothing is half-read.
/// `overrides` are applied to the file's text before anything is checked, so an overridden value meets
/// the same range checks and unit conversions as a written one (an error at it names the override). A
/// quaternion_wxyz override replaces Euler angles; mass_kg replaces density_kg_m3 and vice versa.
/// CaseSpec::source_text is then the text as run: the file with the overrides written in.
engine::CaseSpec load_case(const std::filesystem::path& case_file,
                           std::span<const CaseOverride> overrides = {});

/// Throws InputError naming the case file and `key_path` unless an override of `width` numbers at
/// `key_path` can be applied to this case (the key exists in the schema, takes that many numbers, and
/// the case has the element and section it addresses, e.g. a joint of that name with an altitude trigger).
void validate_override_target(const std::filesystem::path& case_file, std::string_view key_path,
                              std::size_t width);

/// Every key path the case parser accepts ("initial.altitude_km", "component[].shape.radius_m"),
/// including the section and inline tables themselves ("initial", "component[].shape"): the paths of
/// io::case_schema(), in its order.
std::vector<std::string> case_keys();

/// Loads `case_file` like load_case and returns the key paths (as in case_keys()) that the parser looked
/// up, present in the file or not. Lets a test prove the schema holds every key the parser reads (a look-up
/// outside it throws std::logic_error) and no key it never reads.
std::vector<std::string> keys_looked_up(const std::filesystem::path& case_file);

}  // namespace breakup::io
