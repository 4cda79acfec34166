// Determinism pinned by CI (issue 21 item 5): `breakup run` of the two contact examples gives run.h5 files
// whose content digests (io::run_file_digest, docs/output.md "Content digest") equal the committed ones in
// tests/regression/run_digests.txt. A change meant to move results is followed by scripts/pin-run-digests,
// which runs this test with BREAKUP_PIN_RUN_DIGESTS=1: it then rewrites that file instead of comparing.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "io/run_file.hpp"
#include "tests/campaign/campaign_fixtures.hpp"

namespace breakup::test {
namespace {

/// The pinned cases, in file order: multi-body runs whose contacts, splits and releases every result
/// depends on (a one-bit change anywhere in the contact code moves them).
const std::vector<std::string> kPinnedCases{"configs/examples/capsule_in_box.toml",
                                            "configs/examples/two_cubes.toml"};

fs::path digest_file() {
  return source_dir() / "tests/regression/run_digests.txt";
}

/// "<case> <digest>" lines; '#' lines are comments.
std::map<std::string, std::string> read_digests(const fs::path& path) {
  std::map<std::string, std::string> digests;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string name, digest;
    fields >> name >> digest;
    digests[name] = digest;
  }
  return digests;
}

void write_digests(const fs::path& path, const std::map<std::string, std::string>& digests) {
  std::ostringstream text;
  text << "# Content digests of run.h5 (io::run_file_digest, docs/output.md \"Content digest\") of `breakup "
          "run "
          "CASE`,\n# checked by tests/campaign/run_digest_test.cpp. Rewritten by scripts/pin-run-digests "
          "[BUILD_DIR]; do not edit.\n";
  for (const std::string& name : kPinnedCases) text << name << " " << digests.at(name) << "\n";
  std::ofstream out(path, std::ios::trunc);
  out << text.str();
  ASSERT_TRUE(out.good()) << "cannot write " << path;
}

/// Flies `case_file` with the `breakup` executable into a fresh directory; returns the run file's digest.
std::string digest_of_run(const std::string& case_file, const std::string& tag) {
  const fs::path out = fresh_temp_dir(tag) / "run";
  const Result run = breakup("run " + (source_dir() / case_file).string() + " -o " + out.string());
  EXPECT_TRUE(run.code == 0 || run.code == 1) << run.output;  // 1: the run ended with a failure status
  if (!fs::exists(out / "run.h5")) {
    ADD_FAILURE() << "breakup run wrote no run.h5:\n" << run.output;
    return {};
  }
  return io::run_file_digest(out / "run.h5");
}

// Oracle: the committed digests (tests/regression/run_digests.txt), produced by scripts/pin-run-digests from
// this same test; and, independently of them, two runs of a case in two processes give the same digest
// (the wall-clock attributes that differ between them are outside the digest).
TEST(RunDigest, ContactExamplesMatchTheCommittedDigests) {
  std::map<std::string, std::string> actual;
  for (const std::string& name : kPinnedCases) {
    actual[name] = digest_of_run(name, "run_digest_a");
    EXPECT_EQ(digest_of_run(name, "run_digest_b"), actual[name])
        << name << ": two runs of the same case differ";
    EXPECT_EQ(actual[name].size(), 64u) << name;
  }
  if (const char* pin = std::getenv("BREAKUP_PIN_RUN_DIGESTS"); pin != nullptr && std::string(pin) == "1") {
    write_digests(digest_file(), actual);
    std::printf("wrote %s\n", digest_file().c_str());
    for (const std::string& name : kPinnedCases) std::printf("  %s %s\n", name.c_str(), actual[name].c_str());
    return;
  }
  const std::map<std::string, std::string> committed = read_digests(digest_file());
  const fs::path build = campaign_breakup_binary().parent_path().parent_path();
  for (const std::string& name : kPinnedCases) {
    const auto found = committed.find(name);
    const std::string expected = found == committed.end() ? "(none in the file)" : found->second;
    EXPECT_EQ(actual[name], expected)
        << name << ": run.h5 content digest " << actual[name] << ", committed " << expected << " in "
        << digest_file().string()
        << ".\nIf the change was meant to move this case's results, regenerate with:\n  "
        << (source_dir() / "scripts/pin-run-digests").string() << " " << build.string()
        << "\nand commit the file; if not, the change broke bit-identical results (h5diff two run.h5 files "
           "to "
           "see where).";
  }
  EXPECT_EQ(committed.size(), kPinnedCases.size()) << digest_file() << " lists other cases";
}

}  // namespace
}  // namespace breakup::test
