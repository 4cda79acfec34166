#include "engine/record.hpp"

#include <algorithm>
#include <cmath>
#include <span>

namespace breakup::engine {
namespace {

// One budget's columns in a sample row: the quantity, what it was created with, its sources, its residual.
struct BudgetColumns {
  std::string_view quantity;
  std::string_view created;
  std::span<const std::string_view> sources;
  std::string_view residual;
  int width;  // 1 (energy) or 3 (angular momentum vector)
};

constexpr std::string_view kTranslationSources[] = {"work_aero_force_J",
                                                    "work_gravity_J",
                                                    "work_frame_J",
                                                    "work_held_force_J",
                                                    "energy_contacts_translation_J",
                                                    "energy_mass_loss_translation_J"};
constexpr std::string_view kRotationSources[] = {"work_aero_moment_J", "work_held_moment_J",
                                                 "energy_contacts_rotation_J", "energy_mass_loss_rotation_J"};
constexpr std::string_view kMomentumSources[] = {
    "angular_impulse_aero_I_N_m_s", "angular_impulse_held_I_N_m_s", "angular_momentum_contacts_I_N_m_s",
    "angular_momentum_mass_loss_I_N_m_s"};

double magnitude(const double* row, std::string_view name, int width) {
  const double* v = row + body_sample_offset(name);
  double sum = 0.0;
  for (int k = 0; k < width; ++k) sum += v[k] * v[k];
  return std::sqrt(sum);
}

double change(const double* row, const double* before, std::string_view name, int width) {
  const std::size_t offset = body_sample_offset(name);
  double sum = 0.0;
  for (int k = 0; k < width; ++k) {
    const double d = row[offset + k] - before[offset + k];
    sum += d * d;
  }
  return std::sqrt(sum);
}

BudgetResidual largest_residual(const BodyTrack& track, const BudgetColumns& columns) {
  BudgetResidual worst;
  const std::size_t width = body_sample_width();
  const std::size_t t_offset = body_sample_offset("t_s");
  for (std::size_t i = 0; i < track.sample_count(); ++i) {
    const double* row = track.rows.data() + i * width;
    double scale = magnitude(row, columns.created, columns.width);
    for (const std::string_view source : columns.sources) scale += magnitude(row, source, columns.width);
    const double relative =
        magnitude(row, columns.residual, columns.width) / std::max(scale, kBudgetScaleFloor);
    if (!(relative > worst.relative)) continue;
    worst.relative = relative;
    worst.t_s = row[t_offset];
    worst.source = {};
    if (i == 0) continue;
    double largest = -1.0;
    for (const std::string_view source : columns.sources) {
      const double d = change(row, row - width, source, columns.width);
      if (d > largest) {
        largest = d;
        worst.source = source;
      }
    }
  }
  return worst;
}

}  // namespace

std::pair<std::string_view, const BudgetResidual*> TrackBudgetCheck::worst() const {
  std::pair<std::string_view, const BudgetResidual*> result{"translation", &translation};
  if (rotation.relative > result.second->relative) result = {"rotation", &rotation};
  if (angular_momentum.relative > result.second->relative) result = {"angular momentum", &angular_momentum};
  return result;
}

TrackBudgetCheck check_budgets(const BodyTrack& track) {
  TrackBudgetCheck check;
  check.translation = largest_residual(track, {"energy_translation_J", "energy_translation_created_J",
                                               kTranslationSources, "energy_translation_residual_J", 1});
  check.rotation = largest_residual(track, {"energy_rotation_J", "energy_rotation_created_J",
                                            kRotationSources, "energy_rotation_residual_J", 1});
  check.angular_momentum =
      largest_residual(track, {"angular_momentum_I_N_m_s", "angular_momentum_created_I_N_m_s",
                               kMomentumSources, "angular_momentum_residual_I_N_m_s", 3});
  return check;
}

}  // namespace breakup::engine
