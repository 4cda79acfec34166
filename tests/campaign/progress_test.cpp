// Progress where no terminal is (issue 22 item 7): a redirected campaign prints "progress DONE/TOTAL done,
// F failed, ..." lines on stderr (--progress-interval, 0 = none); `breakup run` prints flight time and
// altitude on stderr every --progress-interval of wall time, none with --quiet, and the run file is the same
// either way. And the study's campaign (configs/atv3/study.toml) plans its 823 runs with the distributions of
// configs/atv3/campaign.toml, and its contact-model variant with two more.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <utility>

#include "io/hdf5.hpp"
#include "tests/campaign/campaign_fixtures.hpp"
#include "tests/support/support.hpp"

namespace breakup::test {
namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// `breakup ARGUMENTS` with its stderr to the file `err` (not a terminal), stdout in the result.
Result breakup_to(const std::string& arguments, const fs::path& err) {
  Result result;
  result.code =
      run_command("( " + campaign_breakup_binary().string() + " " + arguments + " 2> " + err.string() + " )",
                  result.output);
  return result;
}

std::size_t count_lines(const std::string& text, const std::regex& pattern) {
  std::size_t count = 0;
  std::stringstream lines(text);
  for (std::string line; std::getline(lines, line);) count += std::regex_search(line, pattern) ? 1 : 0;
  return count;
}

TEST(Progress, RedirectedCampaignPrintsProgressLinesWithTheCounts) {
  const fs::path campaign = write_campaign("progress_campaign", 6);
  const fs::path root = campaign.parent_path();
  // stderr is a file here: the lines, not the terminal's live line.
  const Result result = breakup_to("campaign " + campaign.string() + " -o " + (root / "out").string() +
                                       " --workers 2 --progress-interval 0.001",
                                   root / "err.txt");
  ASSERT_EQ(result.code, 0) << result.output;
  const std::string err = read_text(root / "err.txt");
  EXPECT_EQ(err.find('\r'), std::string::npos) << err;
  // The session's last line, with the final counts.
  EXPECT_EQ(
      count_lines(
          err,
          std::regex(
              R"(^progress 6/6 done, 0 failed, 0 running, [0-9.e+]+ runs/s, ETA 0s \(session ended\)$)")),
      1u)
      << err;
  // Lines while it ran (every 0.5 s tick at least, given the tiny interval): counts never above the total.
  EXPECT_GE(count_lines(err, std::regex(R"(^progress [0-6]/6 done, 0 failed, [0-2] running, )")), 2u) << err;

  // --progress-interval 0: none.
  const fs::path quiet = write_campaign("progress_campaign_off", 2);
  const Result off =
      breakup_to("campaign " + quiet.string() + " -o " + (quiet.parent_path() / "out").string() +
                     " --workers 1 --progress-interval 0",
                 quiet.parent_path() / "err.txt");
  ASSERT_EQ(off.code, 0) << off.output;
  EXPECT_EQ(read_text(quiet.parent_path() / "err.txt").find("progress"), std::string::npos);
  EXPECT_EQ(breakup("resume " + (quiet.parent_path() / "out").string() + " --progress-interval -1").code, 2);
}

TEST(Progress, RunReportsFlightTimeAndAltitudeUnlessQuietWithTheSameRunFile) {
  const fs::path folder = fresh_temp_dir("progress_run");
  const std::string case_file = (source_dir() / "configs/examples/point_mass_short.toml").string();
  // An interval far below a step's wall time: a line after every step.
  const Result loud =
      breakup_to("run " + case_file + " -o " + (folder / "loud").string() + " --progress-interval 1e-9",
                 folder / "loud.txt");
  ASSERT_EQ(loud.code, 0) << loud.output;
  const std::string lines = read_text(folder / "loud.txt");
  EXPECT_GE(count_lines(lines, std::regex(R"(^run +t = [0-9.]+ s, altitude [0-9.]+ km .*wall [0-9]+ s$)")),
            2u)
      << lines;
  const Result quiet = breakup_to(
      "run " + case_file + " -o " + (folder / "quiet").string() + " --progress-interval 1e-9 --quiet",
      folder / "quiet.txt");
  ASSERT_EQ(quiet.code, 0) << quiet.output;
  EXPECT_EQ(read_text(folder / "quiet.txt"), "");
  // The stepping loop with progress is engine::run's: the same results (the run file's content digest).
  const auto digest = [](const fs::path& file) {
    return io::H5File::open_read(file).root().read_attribute<std::string>("content_sha256");
  };
  EXPECT_EQ(digest(folder / "loud" / "run.h5"), digest(folder / "quiet" / "run.h5"));
}

TEST(Study, StudyCampaignPlans823RunsWithTheReferenceCampaignsDistributions) {
  const fs::path study = source_dir() / "configs/atv3/study.toml";
  const fs::path out = fresh_temp_dir("study_plan") / "study";
  const Result plan = breakup("plan " + study.string() + " -o " + out.string());
  ASSERT_EQ(plan.code, 0) << plan.output;
  io::H5File store = io::H5File::open_read(out / "campaign.h5");
  EXPECT_EQ(store.root().read_attribute<std::int64_t>("run_count"), 823);
  EXPECT_EQ(store.root().open_group("inputs").child_names().size(), 6u);
  // The case, seed, design and distributions are configs/atv3/campaign.toml's: the same lines (comments,
  // blank lines and `runs` left out) before [statistics].
  const auto section = [](const std::string& text) {
    std::string kept;
    std::stringstream lines(text.substr(0, text.find("[statistics]")));
    for (std::string line; std::getline(lines, line);)
      if (!line.empty() && line[0] != '#' && line.rfind("runs = ", 0) != 0) kept += line + "\n";
    return kept;
  };
  EXPECT_NE(section(read_text(study)).find("[[parameter]]"), std::string::npos);
  EXPECT_EQ(section(read_text(study)), section(read_text(source_dir() / "configs/atv3/campaign.toml")));

  // The contact-model variant (configs/atv3/README.md): the study's lines, then restitution and friction as
  // uncertain inputs, whose sampled values lie in their ranges U(0, 1) and U(0, 0.5).
  const fs::path contact = source_dir() / "configs/atv3/study_contact.toml";
  const fs::path contact_out = out.parent_path() / "contact";
  const Result contact_plan = breakup("plan " + contact.string() + " -o " + contact_out.string());
  ASSERT_EQ(contact_plan.code, 0) << contact_plan.output;
  const std::string contact_lines = section(read_text(contact));
  EXPECT_EQ(contact_lines.rfind(section(read_text(study)), 0), 0u) << contact_lines;
  io::H5File contact_store = io::H5File::open_read(contact_out / "campaign.h5");
  EXPECT_EQ(contact_store.root().read_attribute<std::int64_t>("run_count"), 823);
  const io::H5Group inputs = contact_store.root().open_group("inputs");
  EXPECT_EQ(inputs.child_names().size(), 8u);
  for (const auto& [name, high] : {std::pair<std::string, double>{"restitution", 1.0}, {"friction", 0.5}}) {
    const std::vector<double> values = inputs.open_dataset(name).read_doubles();
    ASSERT_EQ(values.size(), 823u) << name;
    EXPECT_GE(*std::min_element(values.begin(), values.end()), 0.0) << name;
    EXPECT_LE(*std::max_element(values.begin(), values.end()), high) << name;
    EXPECT_GT(*std::max_element(values.begin(), values.end()), 0.9 * high) << name;  // it does vary
  }
}

}  // namespace
}  // namespace breakup::test
