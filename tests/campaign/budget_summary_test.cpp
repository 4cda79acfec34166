// The per-run budget summary of campaign.h5 /runs (docs/campaign.md): each run's largest relative budget
// residual, its body and where. Run files are hand-built RunRecords with known residuals
// (io::write_run_file).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "engine/record.hpp"
#include "io/campaign_store.hpp"
#include "io/hdf5.hpp"
#include "io/run_file.hpp"
#include "tests/campaign/campaign_fixtures.hpp"

namespace breakup::test {
namespace {

constexpr std::uint64_t kFixtureSeed = 987654321;  // write_campaign's seed

void set(engine::BodyTrack& track, std::size_t row, std::string_view name, double value) {
  track.rows[row * engine::body_sample_width() + engine::body_sample_offset(name)] = value;
}

/// Run k: 0 has no body; 1 one body whose translational residual at t = 10 s is 1.5e-6 J against 100 J
/// created plus 50 J of gravity's work (1e-8); 2 two bodies, the second with a rotational residual of 3e-3 J
/// against 1 J created and 2 J of the aerodynamic moment's work at t = 20 s (1e-3), the first as run 1's.
engine::RunRecord record_of(std::uint64_t k) {
  engine::RunRecord record;
  record.wall_time_s = 0.5;
  const auto track = [](const std::string& name) {
    engine::BodyTrack t;
    t.name = name;
    t.rows.assign(3 * engine::body_sample_width(), 0.0);
    for (std::size_t row = 0; row < 3; ++row) {
      set(t, row, "t_s", 10.0 * static_cast<double>(row));
      set(t, row, "mass_kg", 1.0);
      set(t, row, "energy_translation_created_J", 100.0);
    }
    set(t, 1, "work_gravity_J", 50.0);
    set(t, 1, "energy_translation_residual_J", 1.5e-6);
    set(t, 2, "work_gravity_J", 50.0);
    return t;
  };
  if (k >= 1) record.bodies.push_back(track("capsule"));
  if (k == 2) {
    engine::BodyTrack bay = track("bay");
    for (std::size_t row = 0; row < 3; ++row) set(bay, row, "energy_rotation_created_J", 1.0);
    set(bay, 2, "work_aero_moment_J", 2.0);
    set(bay, 2, "energy_rotation_residual_J", 3e-3);
    record.bodies.push_back(bay);
  }
  return record;
}

// Oracle: the hand-computed residuals above and docs/campaign.md's /runs columns.
TEST(BudgetSummary, MergedStoreNamesEachRunsLargestResidual) {
  const fs::path directory = fresh_temp_dir("budget_summary") / "campaign";
  const Result plan =
      breakup("plan " + write_campaign("budget_summary_file", 3).string() + " -o " + directory.string());
  ASSERT_EQ(plan.code, 0) << plan.output;
  for (std::uint64_t k = 0; k < 3; ++k) {
    io::RunFileMetadata meta;
    meta.campaign_seed = kFixtureSeed;
    meta.run_id = static_cast<std::int64_t>(k);
    io::write_run_file(io::CampaignPaths{directory}.run_file(k), record_of(k), meta);
  }
  const Result merge = breakup("merge " + directory.string());
  ASSERT_EQ(merge.code, 0) << merge.output;
  const io::H5File file = io::H5File::open_read(directory / "campaign.h5");
  const io::H5Group runs = file.root().open_group("runs");
  const std::vector<double> residual = runs.open_dataset("budget_residual").read_doubles();
  ASSERT_EQ(residual.size(), 3u);
  EXPECT_EQ(residual[0], 0.0);
  EXPECT_DOUBLE_EQ(residual[1], 1e-8);
  EXPECT_DOUBLE_EQ(residual[2], 1e-3);
  EXPECT_EQ(runs.open_dataset("budget_residual_body").read_strings(),
            (std::vector<std::string>{"", "capsule", "bay"}));
  EXPECT_EQ(runs.open_dataset("budget_residual_where").read_strings(),
            (std::vector<std::string>{"", "translation at t = 10.000 s, most changed: work_gravity_J",
                                      "rotation at t = 20.000 s, most changed: work_aero_moment_J"}));

  // The report page's rows (scripts/report.py budget_rows, what index.html shows), from the store: run 2 is
  // the one above the 1e-6 target, the median of (0, 1e-8, 1e-3) is 1e-8.
  std::string output;
  ASSERT_TRUE(report_rows(directory / "campaign.h5", "budget_rows", "", output)) << output;
  EXPECT_NE(output.find("median 1e-08, largest 0.001 in run 2 (bay, rotation at t = 20.000 s, most changed: "
                        "work_aero_moment_J); 1 of 3 runs above 1e-06"),
            std::string::npos)
      << output;
  EXPECT_NE(
      output.find("[('2', '0.001', 'bay', 'rotation at t = 20.000 s, most changed: work_aero_moment_J')]"),
      std::string::npos)
      << output;
}

}  // namespace
}  // namespace breakup::test
