// The budget check of a recorded track (engine::check_budgets) on hand-made rows with known residuals.
#include <gtest/gtest.h>

#include "engine/record.hpp"

namespace breakup::engine {
namespace {

void set(BodyTrack& track, std::size_t row, std::string_view name, std::initializer_list<double> values) {
  std::copy(values.begin(), values.end(),
            track.rows.begin() + row * body_sample_width() + body_sample_offset(name));
}

TEST(BudgetCheck, LargestResidualRelativeToTheTermsWithItsTimeAndSource) {
  BodyTrack track;
  track.rows.assign(3 * body_sample_width(), 0.0);
  for (std::size_t row = 0; row < 3; ++row) set(track, row, "t_s", {10.0 * static_cast<double>(row)});
  // Translation: created 100 J; at row 1 gravity did 50 J and the residual is 1.5e-6 J: 1.5e-6 / 150 = 1e-8.
  for (std::size_t row = 0; row < 3; ++row) set(track, row, "energy_translation_created_J", {100.0});
  set(track, 1, "work_gravity_J", {50.0});
  set(track, 1, "energy_translation_residual_J", {1.5e-6});
  set(track, 2, "work_gravity_J", {60.0});
  set(track, 2, "work_aero_force_J", {-20.0});
  set(track, 2, "energy_translation_residual_J", {-1.8e-7});  // 1.8e-7 / 180 = 1e-9
  // Rotation: terms below the floor are judged against kBudgetScaleFloor (1e-9 J): 1e-15 J residual -> 1e-6.
  set(track, 2, "energy_rotation_residual_J", {1e-15});
  // Angular momentum: |created| 5, |aero impulse| 5 (a 3-4-0 vector), residual (0, 3e-6, 4e-6): 5e-6 / 10.
  for (std::size_t row = 0; row < 3; ++row)
    set(track, row, "angular_momentum_created_I_N_m_s", {0.0, 0.0, 5.0});
  set(track, 2, "angular_impulse_aero_I_N_m_s", {3.0, 4.0, 0.0});
  set(track, 2, "angular_impulse_held_I_N_m_s", {0.0, 0.0, 0.0});
  set(track, 2, "angular_momentum_residual_I_N_m_s", {0.0, 3e-6, 4e-6});

  const TrackBudgetCheck check = check_budgets(track);
  EXPECT_DOUBLE_EQ(check.translation.relative, 1e-8);
  EXPECT_EQ(check.translation.t_s, 10.0);
  EXPECT_EQ(check.translation.source, "work_gravity_J");  // the only source that changed into row 1
  EXPECT_DOUBLE_EQ(check.rotation.relative, 1e-6);
  EXPECT_EQ(check.rotation.t_s, 20.0);
  EXPECT_DOUBLE_EQ(check.angular_momentum.relative, 5e-7);
  EXPECT_EQ(check.angular_momentum.source, "angular_impulse_aero_I_N_m_s");
  const auto [part, worst] = check.worst();
  EXPECT_EQ(part, "rotation");
  EXPECT_EQ(worst, &check.rotation);
}

TEST(BudgetCheck, AnEmptyTrackHasNoResidual) {
  const TrackBudgetCheck check = check_budgets(BodyTrack{});
  EXPECT_EQ(check.worst().second->relative, 0.0);
}

}  // namespace
}  // namespace breakup::engine
