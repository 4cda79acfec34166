#include "io/campaign_file.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <sstream>

#include <toml++/toml.h>

#include "io/case_file.hpp"
#include "io/errors.hpp"

namespace breakup::io {
namespace {

namespace fs = std::filesystem;

/// One TOML table of the campaign file with the keys it may hold: every other key is an error at its line.
class StrictTable {
 public:
  StrictTable(const std::string& file, const toml::table& table, std::string path,
              std::initializer_list<std::string_view> allowed)
      : file_(file), table_(table), path_(std::move(path)) {
    for (const auto& [key, node] : table_) {
      if (std::find(allowed.begin(), allowed.end(), key.str()) != allowed.end()) continue;
      std::string accepted;
      for (std::string_view name : allowed) accepted += (accepted.empty() ? "" : ", ") + std::string(name);
      throw error_at(node, std::string(key.str()), "unknown key; accepted here: " + accepted);
    }
  }

  std::string key_path(std::string_view key) const {
    return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
  }
  const toml::node* find(std::string_view key) const { return table_.get(key); }
  const toml::node& required(std::string_view key) const {
    const toml::node* node = find(key);
    if (node == nullptr) throw here("missing required key '" + std::string(key) + "'", key);
    return *node;
  }

  InputError error_at(const toml::node& node, std::string_view key, const std::string& message) const {
    const auto& begin = node.source().begin;
    return InputError(file_, static_cast<int>(begin.line), static_cast<int>(begin.column), key_path(key),
                      message);
  }
  InputError here(const std::string& message, std::string_view key = {}) const {
    const auto& begin = table_.source().begin;
    return InputError(file_, static_cast<int>(begin.line), static_cast<int>(begin.column),
                      key.empty() ? path_ : key_path(key), message);
  }

  double number(const toml::node& node, std::string_view key) const {
    if (const auto* integer = node.as_integer()) return static_cast<double>(integer->get());
    if (const auto* floating = node.as_floating_point()) {
      if (!std::isfinite(floating->get())) throw error_at(node, key, "must be finite");
      return floating->get();
    }
    throw error_at(node, key, "expected a number");
  }
  double number(std::string_view key) const { return number(required(key), key); }
  std::optional<double> optional_number(std::string_view key) const {
    const toml::node* node = find(key);
    if (node == nullptr) return std::nullopt;
    return number(*node, key);
  }

  std::string string(std::string_view key) const {
    const toml::node& node = required(key);
    const auto* text = node.as_string();
    if (text == nullptr || text->get().empty()) throw error_at(node, key, "expected a non-empty string");
    return text->get();
  }

  std::vector<double> numbers(const toml::node& node, std::string_view key) const {
    const auto* array = node.as_array();
    if (array == nullptr || array->empty())
      throw error_at(node, key, "expected a non-empty array of numbers");
    std::vector<double> values;
    for (const toml::node& element : *array) values.push_back(number(element, key));
    return values;
  }
  std::vector<double> numbers(std::string_view key) const { return numbers(required(key), key); }

  const toml::table& table(std::string_view key) const {
    const toml::node& node = required(key);
    const auto* sub = node.as_table();
    if (sub == nullptr) throw error_at(node, key, "expected a table");
    return *sub;
  }

  const std::string& file() const { return file_; }
  const toml::table& raw() const { return table_; }

 private:
  const std::string& file_;
  const toml::table& table_;
  std::string path_;
};

samplers::Distribution parse_distribution(const StrictTable& parameter) {
  const toml::node& node = parameter.required("distribution");
  const std::string path = parameter.key_path("distribution");
  if (const auto* text = node.as_string()) {
    if (text->get() == "haar_quaternion") return samplers::HaarQuaternion{};
    throw parameter.error_at(node, "distribution",
                             "unknown distribution \"" + text->get() +
                                 "\"; accepted: \"haar_quaternion\" or a table {normal | uniform | "
                                 "multivariate_normal | choice = {...}}");
  }
  const auto* table = node.as_table();
  if (table == nullptr || table->size() != 1)
    throw parameter.error_at(node, "distribution",
                             "expected \"haar_quaternion\" or a table with exactly one of normal, uniform, "
                             "multivariate_normal, choice");
  const StrictTable outer(parameter.file(), *table, path,
                          {"normal", "uniform", "multivariate_normal", "choice"});
  const auto entry = *table->begin();
  const std::string kind(entry.first.str());
  const toml::node& kind_node = entry.second;
  const auto* body = kind_node.as_table();
  if (body == nullptr) throw outer.error_at(kind_node, kind, "expected a table");
  if (kind == "normal") {
    const StrictTable normal(parameter.file(), *body, outer.key_path(kind), {"mean", "sigma", "low", "high"});
    return samplers::Normal{normal.number("mean"), normal.number("sigma"), normal.optional_number("low"),
                            normal.optional_number("high")};
  }
  if (kind == "uniform") {
    const StrictTable uniform(parameter.file(), *body, outer.key_path(kind), {"low", "high"});
    return samplers::Uniform{uniform.number("low"), uniform.number("high")};
  }
  if (kind == "choice") {
    const StrictTable choice(parameter.file(), *body, outer.key_path(kind), {"values", "weights"});
    samplers::Choice result{choice.numbers("values"), {}};
    result.weights = choice.find("weights") != nullptr ? choice.numbers("weights")
                                                       : std::vector<double>(result.values.size(), 1.0);
    return result;
  }
  const StrictTable mvn(parameter.file(), *body, outer.key_path(kind), {"mean", "covariance"});
  const std::vector<double> mean = mvn.numbers("mean");
  const toml::node& covariance_node = mvn.required("covariance");
  const auto* rows = covariance_node.as_array();
  if (rows == nullptr || rows->size() != mean.size())
    throw mvn.error_at(covariance_node, "covariance",
                       "expected " + std::to_string(mean.size()) + " rows (the size of mean)");
  samplers::MultivariateNormal result{
      Eigen::VectorXd(static_cast<Eigen::Index>(mean.size())),
      Eigen::MatrixXd(static_cast<Eigen::Index>(mean.size()), static_cast<Eigen::Index>(mean.size()))};
  for (std::size_t i = 0; i < mean.size(); ++i) {
    result.mean(static_cast<Eigen::Index>(i)) = mean[i];
    const std::vector<double> row = mvn.numbers((*rows)[i], "covariance");
    if (row.size() != mean.size())
      throw mvn.error_at((*rows)[i], "covariance",
                         "row " + std::to_string(i) + " has " + std::to_string(row.size()) +
                             " entries, expected " + std::to_string(mean.size()));
    for (std::size_t j = 0; j < mean.size(); ++j)
      result.covariance(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = row[j];
  }
  return result;
}

GridSpec parse_grid(const StrictTable& statistics, std::string_view key) {
  const StrictTable grid(statistics.file(), statistics.table(key), statistics.key_path(key),
                         {"start", "stop", "step"});
  GridSpec spec{grid.number("start"), grid.number("stop"), grid.number("step")};
  if (spec.step == 0.0 || (spec.stop - spec.start) * spec.step < 0.0)
    throw grid.error_at(*grid.find("step"), "step", "must be non-zero with the sign of stop - start");
  return spec;
}

StatisticsSpec parse_statistics(const StrictTable& root) {
  StatisticsSpec spec;
  if (root.find("statistics") == nullptr) return spec;
  const StrictTable statistics(root.file(), root.table("statistics"), "statistics",
                               {"time_grid_s", "altitude_grid_km", "time_bins_s", "pairs"});
  if (statistics.find("time_grid_s") != nullptr) spec.time_grid_s = parse_grid(statistics, "time_grid_s");
  if (statistics.find("altitude_grid_km") != nullptr)
    spec.altitude_grid_km = parse_grid(statistics, "altitude_grid_km");
  if (statistics.find("time_bins_s") != nullptr) spec.time_bins_s = statistics.numbers("time_bins_s");
  if (const toml::node* pairs = statistics.find("pairs")) {
    const auto* array = pairs->as_array();
    if (array == nullptr)
      throw statistics.error_at(*pairs, "pairs", "expected an array of [body, body] pairs");
    for (const toml::node& element : *array) {
      const auto* pair = element.as_array();
      if (pair == nullptr || pair->size() != 2 || !(*pair)[0].is_string() || !(*pair)[1].is_string())
        throw statistics.error_at(element, "pairs", "expected a pair of body names [\"a\", \"b\"]");
      spec.pairs.emplace_back((*pair)[0].as_string()->get(), (*pair)[1].as_string()->get());
    }
  }
  return spec;
}

std::uint64_t parse_seed(const StrictTable& root) {
  const toml::node& node = root.required("seed");
  if (const auto* integer = node.as_integer()) {
    if (integer->get() < 0) throw root.error_at(node, "seed", "must be >= 0");
    return static_cast<std::uint64_t>(integer->get());
  }
  // Seeds above 2^63 - 1 do not fit a TOML integer: a decimal string carries the full 64 bits.
  if (const auto* text = node.as_string()) {
    const std::string& digits = text->get();
    std::uint64_t seed = 0;
    bool valid = !digits.empty() && digits.size() <= 20;
    for (char digit : digits) {
      if (digit < '0' || digit > '9') valid = false;
      const auto value = static_cast<std::uint64_t>(digit - '0');
      if (!valid || seed > (std::numeric_limits<std::uint64_t>::max() - value) / 10) {
        valid = false;
        break;
      }
      seed = seed * 10 + value;
    }
    if (valid) return seed;
  }
  throw root.error_at(node, "seed",
                      "expected an integer >= 0 or a decimal string of a 64-bit unsigned integer");
}

struct ParsedCampaign {
  CampaignSpec spec;
  std::vector<std::pair<int, int>> target_locations;  ///< line, column of each parameter's target
  std::pair<int, int> runs_location;
};

ParsedCampaign parse(const fs::path& file_name, std::string_view text) {
  const std::string file = file_name.string();
  toml::table document;
  try {
    document = toml::parse(text, file);
  } catch (const toml::parse_error& error) {
    throw InputError(file, static_cast<int>(error.source().begin.line),
                     static_cast<int>(error.source().begin.column), "", std::string(error.description()));
  }
  const StrictTable root(file, document, "",
                         {"name", "case", "runs", "seed", "design", "parameter", "statistics"});
  ParsedCampaign parsed;
  CampaignSpec& spec = parsed.spec;
  spec.source_path = fs::absolute(file_name).lexically_normal();
  spec.source_text = std::string(text);
  spec.name = root.find("name") != nullptr ? root.string("name") : file_name.stem().string();
  spec.case_path =
      InputRedirect::apply((spec.source_path.parent_path() / root.string("case")).lexically_normal());

  const toml::node& runs = root.required("runs");
  const auto* runs_integer = runs.as_integer();
  if (runs_integer == nullptr || runs_integer->get() <= 0)
    throw root.error_at(runs, "runs", "expected an integer >= 1 (the number of runs N)");
  spec.run_count = static_cast<std::uint64_t>(runs_integer->get());
  if (spec.run_count > kMaxRunCount)
    throw root.error_at(runs, "runs", run_count_limit_message(spec.run_count));
  parsed.runs_location = {static_cast<int>(runs.source().begin.line),
                          static_cast<int>(runs.source().begin.column)};
  spec.seed = parse_seed(root);

  const toml::node& design = root.required("design");
  const std::array<std::pair<std::string_view, samplers::Design>, 3> designs{{
      {"monte_carlo", samplers::Design::monte_carlo},
      {"latin_hypercube", samplers::Design::latin_hypercube},
      {"sobol", samplers::Design::sobol},
  }};
  const auto* design_text = design.as_string();
  const auto found = std::find_if(designs.begin(), designs.end(), [&](const auto& entry) {
    return design_text != nullptr && entry.first == design_text->get();
  });
  if (found == designs.end())
    throw root.error_at(design, "design", "expected \"monte_carlo\", \"latin_hypercube\" or \"sobol\"");
  spec.design = found->second;

  const toml::node& parameters = root.required("parameter");
  const auto* parameter_array = parameters.as_array();
  if (parameter_array == nullptr || parameter_array->empty() || !parameter_array->is_array_of_tables())
    throw root.error_at(parameters, "parameter", "expected one or more [[parameter]] tables");
  for (std::size_t i = 0; i < parameter_array->size(); ++i) {
    const StrictTable parameter(file, *(*parameter_array)[i].as_table(),
                                "parameter[" + std::to_string(i) + "]", {"name", "target", "distribution"});
    CampaignParameter entry;
    entry.name = parameter.string("name");
    for (char c : entry.name)
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_'))
        throw parameter.error_at(*parameter.find("name"), "name", "use letters, digits and '_' only");
    for (const CampaignParameter& earlier : spec.parameters)
      if (earlier.name == entry.name)
        throw parameter.error_at(*parameter.find("name"), "name",
                                 "duplicate parameter name \"" + entry.name + "\"");
    entry.target = parameter.string("target");
    entry.unit = unit_of_key(entry.target);
    entry.distribution = parse_distribution(parameter);
    const std::string problem = samplers::validate(entry.distribution);
    if (!problem.empty()) throw parameter.error_at(*parameter.find("distribution"), "distribution", problem);
    const toml::node& distribution_node = *parameter.find("distribution");
    entry.distribution_line = static_cast<int>(distribution_node.source().begin.line);
    entry.distribution_column = static_cast<int>(distribution_node.source().begin.column);
    const toml::node& target = *parameter.find("target");
    parsed.target_locations.emplace_back(static_cast<int>(target.source().begin.line),
                                         static_cast<int>(target.source().begin.column));
    spec.parameters.push_back(std::move(entry));
  }
  const std::string problem = samplers::validate(spec.sampler_parameters(), spec.run_count, spec.design);
  if (!problem.empty())
    throw InputError(file, parsed.runs_location.first, parsed.runs_location.second, "runs", problem);
  spec.statistics = parse_statistics(root);
  return parsed;
}

}  // namespace

std::string run_count_limit_message(std::uint64_t runs) {
  return std::to_string(runs) + " runs: above the limit of " + std::to_string(kMaxRunCount) +
         " runs a campaign may have (planning holds every run's inputs in memory, about 300 B a run, and "
         "campaign.h5 keeps a row per run); split the study into campaigns of different seeds";
}

std::vector<samplers::Parameter> CampaignSpec::sampler_parameters() const {
  std::vector<samplers::Parameter> result;
  result.reserve(parameters.size());
  for (const CampaignParameter& parameter : parameters)
    result.push_back({parameter.name, parameter.distribution});
  return result;
}

CampaignSpec parse_campaign(const fs::path& file_name, std::string_view text) {
  return parse(file_name, text).spec;
}

CampaignSpec load_campaign(const fs::path& campaign_file) {
  const std::string text = read_text_file(campaign_file);
  ParsedCampaign parsed = parse(campaign_file, text);
  CampaignSpec& spec = parsed.spec;
  if (!fs::is_regular_file(spec.case_path)) {
    throw InputError(campaign_file.string(), 0, 0, "case",
                     "case file " + spec.case_path.string() + " not found");
  }
  for (std::size_t i = 0; i < spec.parameters.size(); ++i) {
    const CampaignParameter& parameter = spec.parameters[i];
    try {
      validate_override_target(spec.case_path, parameter.target,
                               static_cast<std::size_t>(samplers::value_width(parameter.distribution)));
    } catch (const InputError& error) {
      throw InputError(campaign_file.string(), parsed.target_locations[i].first,
                       parsed.target_locations[i].second, "parameter[" + std::to_string(i) + "].target",
                       error.what());
    }
  }
  return std::move(parsed.spec);
}

std::string_view design_name(samplers::Design design) {
  switch (design) {
    case samplers::Design::monte_carlo:
      return "monte_carlo";
    case samplers::Design::latin_hypercube:
      return "latin_hypercube";
    case samplers::Design::sobol:
      return "sobol";
  }
  return "unknown";
}

std::string unit_of_key(std::string_view key_path) {
  const std::string_view leaf = key_path.substr(key_path.rfind('.') + 1);
  // Longest suffix first: "_deg_s" before "_s".
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 12> suffixes{{
      {"_deg_s", "deg/s"},
      {"_rad_s", "rad/s"},
      {"_m_s", "m/s"},
      {"_kg_m3", "kg/m^3"},
      {"_km", "km"},
      {"_deg", "deg"},
      {"_rad", "rad"},
      {"_m", "m"},
      {"_s", "s"},
      {"_K", "K"},
      {"_kg", "kg"},
      {"_m2", "m^2"},
  }};
  for (const auto& [suffix, unit] : suffixes)
    if (leaf.size() > suffix.size() && leaf.substr(leaf.size() - suffix.size()) == suffix)
      return std::string(unit);
  return "1";
}

std::vector<fs::path> case_dependencies(const fs::path& case_file) {
  toml::table root;
  try {
    root = toml::parse(read_text_file(case_file), case_file.string());
  } catch (const toml::parse_error& error) {
    throw InputError(case_file.string(), static_cast<int>(error.source().begin.line),
                     static_cast<int>(error.source().begin.column), "", std::string(error.description()));
  }
  const fs::path folder = fs::absolute(case_file).parent_path();
  const auto resolved = [&](const std::string& value) {
    const fs::path path(value);
    return InputRedirect::apply((path.is_absolute() ? path : folder / path).lexically_normal());
  };
  std::vector<fs::path> files;
  if (const auto named = root["materials_file"].value<std::string>()) {
    files.push_back(resolved(*named));
  } else {
    for (fs::path dir = folder.lexically_normal();; dir = dir.parent_path()) {
      if (fs::is_regular_file(dir / "materials.toml")) {
        files.push_back(dir / "materials.toml");
        break;
      }
      if (dir == dir.parent_path()) break;
    }
  }
  if (const toml::array* components = root["component"].as_array())
    for (const toml::node& component : *components)
      if (const auto mesh = component.at_path("mesh").value<std::string>()) files.push_back(resolved(*mesh));
  if (const auto table = root.at_path("environment.atmosphere.table").value<std::string>())
    files.push_back(resolved(*table));
  if (const auto table = root.at_path("engine.point_mass.cd_table").value<std::string>())
    files.push_back(resolved(*table));
  std::sort(files.begin(), files.end());
  files.erase(std::unique(files.begin(), files.end()), files.end());
  return files;
}

std::string read_text_file(const fs::path& path) {
  std::ifstream stream(path, std::ios::binary);
  if (!stream) throw InputError(path.string(), 0, 0, "", "cannot read the file");
  std::ostringstream content;
  content << stream.rdbuf();
  return content.str();
}

std::string sha256_hex(std::string_view bytes) {
  // FIPS 180-4 §4.2.2 constants and §5.3.3 initial hash value.
  static constexpr std::array<std::uint32_t, 64> k{
      0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
      0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
      0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
      0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
      0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
      0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
      0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
      0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};
  std::array<std::uint32_t, 8> hash{0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                                    0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  const auto rotr = [](std::uint32_t x, int n) { return (x >> n) | (x << (32 - n)); };
  // Padding (§5.1.1): 0x80, zeros to 56 mod 64, then the bit length as a big-endian 64-bit integer.
  std::string message(bytes);
  const std::uint64_t bit_length = static_cast<std::uint64_t>(bytes.size()) * 8;
  message.push_back(static_cast<char>(0x80));
  while (message.size() % 64 != 56) message.push_back('\0');
  for (int shift = 56; shift >= 0; shift -= 8)
    message.push_back(static_cast<char>((bit_length >> shift) & 0xff));
  std::array<std::uint32_t, 64> w{};
  for (std::size_t block = 0; block < message.size(); block += 64) {
    for (std::size_t t = 0; t < 16; ++t) {
      w[t] = 0;
      for (std::size_t b = 0; b < 4; ++b)
        w[t] = (w[t] << 8) | static_cast<unsigned char>(message[block + 4 * t + b]);
    }
    for (std::size_t t = 16; t < 64; ++t) {
      const std::uint32_t s0 = rotr(w[t - 15], 7) ^ rotr(w[t - 15], 18) ^ (w[t - 15] >> 3);
      const std::uint32_t s1 = rotr(w[t - 2], 17) ^ rotr(w[t - 2], 19) ^ (w[t - 2] >> 10);
      w[t] = w[t - 16] + s0 + w[t - 7] + s1;
    }
    std::array<std::uint32_t, 8> v = hash;  // a, b, c, d, e, f, g, h
    for (std::size_t t = 0; t < 64; ++t) {
      const std::uint32_t big_s1 = rotr(v[4], 6) ^ rotr(v[4], 11) ^ rotr(v[4], 25);
      const std::uint32_t ch = (v[4] & v[5]) ^ (~v[4] & v[6]);
      const std::uint32_t t1 = v[7] + big_s1 + ch + k[t] + w[t];
      const std::uint32_t big_s0 = rotr(v[0], 2) ^ rotr(v[0], 13) ^ rotr(v[0], 22);
      const std::uint32_t maj = (v[0] & v[1]) ^ (v[0] & v[2]) ^ (v[1] & v[2]);
      const std::uint32_t t2 = big_s0 + maj;
      v = {t1 + t2, v[0], v[1], v[2], v[3] + t1, v[4], v[5], v[6]};
    }
    for (std::size_t i = 0; i < 8; ++i) hash[i] += v[i];
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  for (std::uint32_t word : hash)
    for (int shift = 28; shift >= 0; shift -= 4) hex.push_back(kHex[(word >> shift) & 0xf]);
  return hex;
}

}  // namespace breakup::io
