#include "io/atmosphere_file.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "engine/atmosphere.hpp"

namespace breakup::io {
namespace {

enum class Key {
  altitude,
  temperature,
  density,
  molar_mass,
  gamma,
  n_N2,
  n_O2,
  n_O,
  n_He,
  n_Ar,
  n_N,
  n_H,
};
constexpr std::size_t key_count = 12;
constexpr std::array<std::string_view, key_count> key_names{
    "altitude_km", "temperature_K", "density_kg_m3", "molar_mass_kg_mol", "gamma",  "n_N2_m3",
    "n_O2_m3",     "n_O_m3",        "n_He_m3",       "n_Ar_m3",           "n_N_m3", "n_H_m3"};

std::string_view name(Key key) {
  return key_names[static_cast<std::size_t>(key)];
}
bool is_species(Key key) {
  return key >= Key::n_N2;
}
bool is_bulk(Key key) {
  return key == Key::density || key == Key::molar_mass || key == Key::gamma;
}

std::optional<Key> key_of(std::string_view text) {
  const auto it = std::find(key_names.begin(), key_names.end(), text);
  if (it == key_names.end()) return std::nullopt;
  return static_cast<Key>(it - key_names.begin());
}

struct Field {
  std::string_view text;  // trimmed
  int column = 0;         // 1-based character column where the field's text starts
};

std::string_view trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t");
  return text.substr(first, last - first + 1);
}

std::vector<Field> split(std::string_view line) {
  std::vector<Field> fields;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    const std::size_t end = comma == std::string_view::npos ? line.size() : comma;
    const std::string_view raw = line.substr(start, end - start);
    const std::size_t lead = std::min(raw.find_first_not_of(" \t"), raw.size());
    fields.push_back({trim(raw), static_cast<int>(start + lead) + 1});
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

class Reader {
 public:
  explicit Reader(std::filesystem::path path) : path_(std::move(path)), file_(path_.string()) {}

  [[noreturn]] void fail(int line, int column, std::string_view key, const std::string& what) const {
    std::string message = file_ + ':' + std::to_string(line) + ':' + std::to_string(column) + ": ";
    if (!key.empty()) message += std::string(key) + ": ";
    throw AtmosphereFileError(message + what);
  }

  std::vector<engine::AtmosphereRow> read() {
    std::ifstream in(path_);
    if (!in) fail(1, 1, "", std::string("cannot open the file: ") + std::strerror(errno));
    std::string line;
    int line_number = 0;
    int last_line = 1;
    while (std::getline(in, line)) {
      ++line_number;
      std::string_view text = line;
      if (line_number == 1 && text.starts_with("\xEF\xBB\xBF"))
        text.remove_prefix(3);  // UTF-8 byte order mark
      if (text.ends_with('\r')) text.remove_suffix(1);
      const std::string_view content = trim(text);
      if (content.empty() || content.front() == '#') continue;
      last_line = line_number;
      if (columns_.empty()) {
        read_header(text, line_number);
      } else {
        read_row(text, line_number);
      }
    }
    if (in.bad()) fail(line_number + 1, 1, "", std::string("read error: ") + std::strerror(errno));
    if (columns_.empty())
      fail(1, 1, "", "no header row (expected column keys such as altitude_km, temperature_K)");
    if (rows_.size() < 2) {
      fail(last_line, 1, "", "at least 2 data rows are needed, found " + std::to_string(rows_.size()));
    }
    return std::move(rows_);
  }

 private:
  void read_header(std::string_view text, int line_number) {
    header_line_ = line_number;
    std::optional<Field> first_bulk, first_species;
    for (const Field& field : split(text)) {
      if (field.text.empty()) fail(line_number, field.column, "", "empty column key");
      const std::optional<Key> key = key_of(field.text);
      if (!key) {
        fail(
            line_number, field.column, field.text,
            "unknown column (expected altitude_km, temperature_K and either density_kg_m3, molar_mass_kg_mol "
            "[, gamma] or species n_N2_m3, n_O2_m3, n_O_m3, n_He_m3, n_Ar_m3, n_N_m3, n_H_m3)");
      }
      if (std::find(columns_.begin(), columns_.end(), *key) != columns_.end()) {
        fail(line_number, field.column, field.text, "duplicate column");
      }
      if (is_bulk(*key) && !first_bulk) first_bulk = field;
      if (is_species(*key) && !first_species) first_species = field;
      columns_.push_back(*key);
    }
    if (first_bulk && first_species) {
      const Field& later = first_bulk->column > first_species->column ? *first_bulk : *first_species;
      fail(line_number, later.column, later.text,
           "density/molar-mass columns and species columns cannot be combined; use one set");
    }
    const auto require = [&](Key key) {
      if (std::find(columns_.begin(), columns_.end(), key) == columns_.end()) {
        fail(line_number, 1, name(key), "missing column");
      }
    };
    require(Key::altitude);
    require(Key::temperature);
    altitude_index_ = static_cast<std::size_t>(std::find(columns_.begin(), columns_.end(), Key::altitude) -
                                               columns_.begin());
    if (first_species) return;
    if (!first_bulk) {
      fail(line_number, 1, "",
           "no density columns: give density_kg_m3 and molar_mass_kg_mol, or species columns n_<species>_m3");
    }
    require(Key::density);
    require(Key::molar_mass);
  }

  double parse(const Field& field, Key key, int line_number) const {
    std::string_view text = field.text;
    if (text.empty()) fail(line_number, field.column, name(key), "missing value");
    if (text.front() == '+') text.remove_prefix(1);
    double value = 0.0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
      std::string what = "'";  // appended piecewise: g++ 12 -O2 warns falsely (-Wrestrict) on "'" + string
      what.append(field.text).append("' is not a finite number");
      fail(line_number, field.column, name(key), what);
    }
    return value;
  }

  void read_row(std::string_view text, int line_number) {
    const std::vector<Field> fields = split(text);
    if (fields.size() > columns_.size()) {
      fail(line_number, fields[columns_.size()].column, "",
           "more values than the " + std::to_string(columns_.size()) + " columns of the header (line " +
               std::to_string(header_line_) + ")");
    }
    if (fields.size() < columns_.size()) {
      fail(line_number, static_cast<int>(text.size()) + 1, name(columns_[fields.size()]), "missing value");
    }
    engine::AtmosphereRow row;
    engine::SpeciesNumberDensities species;
    double species_sum_m3 = 0.0;
    int first_species_column = 0;
    for (std::size_t c = 0; c < fields.size(); ++c) {
      const Field& field = fields[c];
      const Key key = columns_[c];
      const double value = parse(field, key, line_number);
      const auto require_positive = [&](double minimum, const char* what) {
        if (!(value > minimum)) fail(line_number, field.column, name(key), std::string(what));
      };
      switch (key) {
        case Key::altitude:
          row.altitude_m = value * 1e3;
          break;
        case Key::temperature:
          require_positive(0.0, "temperature must be positive");
          row.temperature_K = value;
          break;
        case Key::density:
          require_positive(0.0, "density must be positive");
          row.density_kg_m3 = value;
          break;
        case Key::molar_mass:
          require_positive(0.0, "molar mass must be positive");
          row.molar_mass_kg_mol = value;
          break;
        case Key::gamma:
          require_positive(1.0, "gamma must be above 1");
          row.gamma = value;
          break;
        default:
          if (value < 0.0) fail(line_number, field.column, name(key), "number density must not be negative");
          if (first_species_column == 0) first_species_column = field.column;
          species_sum_m3 += value;
          species_field(species, key) = value;
          break;
      }
    }
    if (first_species_column > 0) {
      if (!(species_sum_m3 > 0.0)) {
        fail(line_number, first_species_column, "", "the species number densities sum to zero");
      }
      row = engine::row_from_composition(row.altitude_m, row.temperature_K, species);
    }
    const std::string altitude_text(fields[altitude_index_].text);
    if (!rows_.empty() && !(row.altitude_m > rows_.back().altitude_m)) {
      fail(line_number, fields[altitude_index_].column, name(Key::altitude),
           "altitudes must be strictly ascending: " + altitude_text + " after " + previous_altitude_text_);
    }
    previous_altitude_text_ = altitude_text;
    rows_.push_back(row);
  }

  static double& species_field(engine::SpeciesNumberDensities& n, Key key) {
    switch (key) {
      case Key::n_N2:
        return n.N2_m3;
      case Key::n_O2:
        return n.O2_m3;
      case Key::n_O:
        return n.O_m3;
      case Key::n_He:
        return n.He_m3;
      case Key::n_Ar:
        return n.Ar_m3;
      case Key::n_N:
        return n.N_m3;
      default:
        return n.H_m3;
    }
  }

  std::filesystem::path path_;
  std::string file_;
  std::vector<Key> columns_;
  std::size_t altitude_index_ = 0;
  std::string previous_altitude_text_;
  int header_line_ = 0;
  std::vector<engine::AtmosphereRow> rows_;
};

}  // namespace

std::vector<engine::AtmosphereRow> load_atmosphere_csv(const std::filesystem::path& path) {
  return Reader(path).read();
}

}  // namespace breakup::io
