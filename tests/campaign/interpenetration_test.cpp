// The interpenetration monitor's results through the campaign tools (issue 21): status code 4 in the store,
// the deepest per run in campaign.h5 /runs, `breakup status` and `breakup report`. Run files are hand-built
// RunRecords written by io::write_run_file, so every expected value below is the one written.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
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

/// Run k of a 4-run campaign: 0 completed without overlap, 1 completed with a shallow overlap, 2 ended
/// failed_interpenetration (the deepest), 3 completed slightly deeper than run 1.
engine::RunRecord record_of(std::uint64_t k) {
  engine::RunRecord record;
  record.wall_time_s = 0.5;
  record.counters.interpenetration_checks = 40 + k;
  const auto found = [](double t_s, double depth_m) {
    return engine::Interpenetration{t_s,           "propulsion_bay", "equipped_bay",
                                    "eeb_frustum", depth_m,          {1.0, 2.0, 3.0}};
  };
  if (k == 1) record.deepest = found(12.5, 3e-4);
  if (k == 2) {
    record.status = engine::RunStatus::failed_interpenetration;
    record.message = "bodies propulsion_bay and equipped_bay are inside each other";
    record.interpenetrations = {found(20.0, 1e-3), found(20.5, 0.034)};
    record.deepest = record.interpenetrations.back();
  }
  if (k == 3) record.deepest = found(7.25, 4e-4);
  record.counters.max_interpenetration_m = record.deepest.depth_m;
  return record;
}

fs::path planned_directory_with_run_files(const std::string& tag) {
  const fs::path directory = fresh_temp_dir(tag) / "campaign";
  const Result plan =
      breakup("plan " + write_campaign(tag + "_file", 4).string() + " -o " + directory.string());
  EXPECT_EQ(plan.code, 0) << plan.output;
  const io::CampaignPaths paths{directory};
  for (std::uint64_t k = 0; k < 4; ++k) {
    io::RunFileMetadata meta;
    meta.case_name = "point_mass_short";
    meta.campaign_seed = kFixtureSeed;
    meta.run_id = static_cast<std::int64_t>(k);
    io::write_run_file(paths.run_file(k), record_of(k), meta);
  }
  return directory;
}

// Oracle: engine::RunStatus::failed_interpenetration = 4 (engine/record.hpp) and docs/campaign.md: a
// deterministic simulation outcome (not retried), spelled out in the codes attribute; a run file with status
// 4 validates, and its summary carries the deepest interpenetration as written.
TEST(Interpenetration, StatusCodeFourIsASimulationOutcome) {
  EXPECT_EQ(static_cast<int>(io::RunOutcome::failed_interpenetration), 4);
  EXPECT_EQ(io::to_string(io::RunOutcome::failed_interpenetration), "failed_interpenetration");
  EXPECT_FALSE(io::is_transient(io::RunOutcome::failed_interpenetration));
  EXPECT_NE(io::run_outcome_codes().find(
                ",3=failed_capacity,4=failed_interpenetration,5=failed_embree,10=crashed,"),
            std::string::npos)
      << io::run_outcome_codes();
  const fs::path file = fresh_temp_dir("interpenetration_validate") / "run_000002.h5";
  io::RunFileMetadata meta;
  meta.campaign_seed = kFixtureSeed;
  meta.run_id = 2;
  io::write_run_file(file, record_of(2), meta);
  for (const io::RunFileCheck check : {io::RunFileCheck::attributes, io::RunFileCheck::full}) {
    std::string problem;
    const auto summary = io::validate_run_file(file, kFixtureSeed, 2, &problem, check);
    ASSERT_TRUE(summary) << problem;
    EXPECT_EQ(summary->outcome, io::RunOutcome::failed_interpenetration);
    EXPECT_EQ(summary->deepest.depth_m, 0.034);
    EXPECT_EQ(summary->deepest.t_s, 20.5);
    EXPECT_EQ(summary->deepest.body_inside, "propulsion_bay");
    EXPECT_EQ(summary->deepest.body_solid, "equipped_bay");
    EXPECT_EQ(summary->deepest.component_solid, "eeb_frustum");
  }
}

// Oracle: the four hand-built run files (record_of): 3 completed, 1 failed_interpenetration, the deepest
// 0.034 m in run 2 at 20.5 s.
TEST(Interpenetration, StatusCountsTheRunsAndNamesTheDeepest) {
  const fs::path directory = planned_directory_with_run_files("interpenetration_status");
  const Result status = breakup("status " + directory.string());
  ASSERT_EQ(status.code, 0) << status.output;
  EXPECT_NE(status.output.find("runs      4 of 4 have a run file"), std::string::npos) << status.output;
  EXPECT_NE(status.output.find("outcomes  3 completed, 1 failed_interpenetration (of 4 run files)"),
            std::string::npos)
      << status.output;
  EXPECT_NE(
      status.output.find("inside    1 failed_interpenetration; deepest interpenetration 0.034 m in run 2: "
                         "propulsion_bay inside equipped_bay (component eeb_frustum) at t = 20.500 s"),
      std::string::npos)
      << status.output;
}

TEST(Interpenetration, StatusWithoutOverlapSaysSo) {
  const fs::path directory = fresh_temp_dir("interpenetration_none") / "campaign";
  ASSERT_EQ(breakup("plan " + write_campaign("interpenetration_none_file", 2).string() + " -o " +
                    directory.string())
                .code,
            0);
  for (std::uint64_t k = 0; k < 2; ++k) {
    io::RunFileMetadata meta;
    meta.campaign_seed = kFixtureSeed;
    meta.run_id = static_cast<std::int64_t>(k);
    io::write_run_file(io::CampaignPaths{directory}.run_file(k), record_of(0), meta);
  }
  const Result status = breakup("status " + directory.string());
  EXPECT_NE(
      status.output.find("inside    0 failed_interpenetration; no run file has two bodies inside each other"),
      std::string::npos)
      << status.output;
}

// Oracle: docs/campaign.md, /runs: status 4 and each run's deepest interpenetration as its run file says; the
// report counts the failed_interpenetration run and names the deepest (docs/statistics.md, /stats/failures).
TEST(Interpenetration, MergedStoreAndReportCarryTheDeepest) {
  const fs::path directory = planned_directory_with_run_files("interpenetration_merge");
  const Result merge = breakup("merge " + directory.string());
  ASSERT_EQ(merge.code, 0) << merge.output;
  {
    const io::H5File file = io::H5File::open_read(directory / "campaign.h5");
    const io::H5Group runs = file.root().open_group("runs");
    EXPECT_EQ(runs.open_dataset("status").read_int32(), (std::vector<std::int32_t>{0, 0, 4, 0}));
    EXPECT_EQ(runs.open_dataset("max_interpenetration_m").read_doubles(),
              (std::vector<double>{0.0, 3e-4, 0.034, 4e-4}));
    EXPECT_EQ(runs.open_dataset("deepest_interpenetration_t_s").read_doubles(),
              (std::vector<double>{0.0, 12.5, 20.5, 7.25}));
    EXPECT_EQ(runs.open_dataset("deepest_interpenetration_body_inside").read_strings(),
              (std::vector<std::string>{"", "propulsion_bay", "propulsion_bay", "propulsion_bay"}));
    EXPECT_EQ(runs.open_dataset("deepest_interpenetration_body_solid").read_strings(),
              (std::vector<std::string>{"", "equipped_bay", "equipped_bay", "equipped_bay"}));
    EXPECT_EQ(runs.open_dataset("max_interpenetration_m").read_attribute<std::string>("unit"), "m");
  }
  const Result report = breakup("report " + directory.string() + " --no-figures");
  ASSERT_EQ(report.code, 0) << report.output;
  EXPECT_NE(
      report.output.find("inside      1 runs failed_interpenetration; deepest interpenetration 0.034 m in "
                         "run 2: propulsion_bay inside equipped_bay at t = 20.500 s"),
      std::string::npos)
      << report.output;
  const io::H5File file = io::H5File::open_read(directory / "campaign.h5");
  const io::H5Group failures = file.root().open_group("stats").open_group("failures");
  EXPECT_EQ(failures.read_attribute<std::int64_t>("runs_failed"), 1);
  EXPECT_EQ(failures.read_attribute<std::int64_t>("runs_failed_interpenetration"), 1);
  EXPECT_EQ(failures.read_attribute<double>("deepest_interpenetration_m"), 0.034);
  EXPECT_EQ(failures.read_attribute<std::int64_t>("deepest_interpenetration_run_id"), 2);
  EXPECT_EQ(failures.read_attribute<double>("deepest_interpenetration_t_s"), 20.5);
  EXPECT_EQ(failures.read_attribute<std::string>("deepest_interpenetration_body_inside"), "propulsion_bay");
  EXPECT_EQ(failures.read_attribute<std::string>("deepest_interpenetration_body_solid"), "equipped_bay");
  // The report page's rows (scripts/report.py interpenetration_rows, what index.html shows), from the store.
  std::string output;
  ASSERT_TRUE(
      report_rows(directory / "campaign.h5", "interpenetration_rows", ", f['stats/failures'].attrs", output))
      << output;
  EXPECT_NE(output.find("('failed_interpenetration', '1')"), std::string::npos) << output;
  EXPECT_NE(
      output.find("0.034 m in run 2: propulsion_bay inside equipped_bay at t = 20.5 s; 3 of 4 runs have "
                  "bodies inside each other"),
      std::string::npos)
      << output;
  EXPECT_NE(
      output.find("[('2', 'failed_interpenetration', '0.034', '20.5', 'propulsion_bay', 'equipped_bay'), "
                  "('3', 'completed', '0.0004', '7.25'"),
      std::string::npos)
      << output;

  std::ifstream csv(directory / "report/csv/failures.csv");
  const std::string text{std::istreambuf_iterator<char>(csv), std::istreambuf_iterator<char>()};
  EXPECT_NE(text.find("4,1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("# failed_interpenetration 1; deepest interpenetration 0.034000000000000002 m in run 2 "
                      "(propulsion_bay "
                      "inside equipped_bay at t = 20.5 s)"),
            std::string::npos)
      << text;
}

// Between samples: run 33 of the study's contact variant (configs/atv3/study_contact.toml with runs = 64; its
// seed's restitution 0.0033, friction 0.37). At t = 338.311211 s, a step between output samples, the cap and
// the equipped bay meet 4.2 mm of penetration along the contacts' normals and the monitor, which also
// measures such steps, finds a vertex of equipped_bay 2.111 mm inside cap's epm_cap_rear_cone, past
// collision.max_interpenetration_m = 2 mm: the run ends failed_interpenetration there, with that instant as
// its last sample. Oracle: tests/benchmarks/overlap_oracle.py --run on that run file (it rebuilds the
// collision solids as convex pieces from the case text, independent of the engine's geometry code): the
// separating-axis depth of cap's epm_cap_rear_cone and equipped_bay's epm_rack_mount_4 is 2.122 mm, the
// deepest vertex 2.11103 mm (the engine: 2.1110308 mm). A change of the engine's path moves this run:
// re-derive the oracle's number, do not loosen the bound.
TEST(Interpenetration, ContactsDeeperThanTheSkinBetweenSamplesAreMeasuredByTheMonitor) {
  const fs::path root = fresh_temp_dir("interpenetration_between_samples");
  std::ifstream in(source_dir() / "configs/atv3/study_contact.toml");
  std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const auto replace = [&](const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  replace("\nruns = 823\n", "\nruns = 64\n");
  replace("\ncase = \"nominal.toml\"\n",
          "\ncase = \"" + (source_dir() / "configs/atv3/nominal.toml").string() + "\"\n");
  const fs::path campaign = write_file(root / "contact64.toml", text);
  ASSERT_EQ(breakup("plan " + campaign.string() + " -o " + (root / "plan").string()).code, 0);
  const Result rerun = breakup("rerun " + (root / "plan").string() + " --runs 33 -o " +
                               (root / "r33").string() + " --workers 1");
  ASSERT_EQ(rerun.code, 1) << rerun.output;  // 1: a run failed
  const io::H5File file = io::H5File::open_read(root / "r33/runs/run_000033.h5");
  const io::H5Group top = file.root();
  const double deepest = top.read_attribute<double>("max_interpenetration_m");
  const double when = top.read_attribute<double>("deepest_interpenetration_t_s");
  EXPECT_NEAR(deepest, 2.11103e-3, 1e-8);
  EXPECT_NEAR(when, 338.311211, 1e-6);
  EXPECT_GT(std::abs(when - 0.5 * std::round(when / 0.5)), 1e-3) << "not an output sample (0.5 s apart)";
  EXPECT_EQ(top.read_attribute<std::string>("deepest_interpenetration_body_inside"), "equipped_bay");
  EXPECT_EQ(top.read_attribute<std::string>("deepest_interpenetration_body_solid"), "cap");
  EXPECT_EQ(top.read_attribute<std::string>("deepest_interpenetration_component_solid"), "epm_cap_rear_cone");
  // The contacts' own measure, along their normals, over-states it (docs/output.md max_penetration_m).
  EXPECT_GT(top.read_attribute<double>("max_penetration_m"), 1.5 * deepest);
  EXPECT_EQ(top.read_attribute<std::string>("status"), "failed_interpenetration");
}

}  // namespace
}  // namespace breakup::test
