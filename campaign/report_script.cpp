#include "campaign/report_script.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <system_error>

#include "io/errors.hpp"
#include "statistics/report.hpp"

extern char** environ;

namespace breakup::campaign {

namespace fs = std::filesystem;

fs::path find_report_script(const std::optional<fs::path>& option) {
  if (option) return *option;
  if (const char* source = std::getenv("BREAKUP_SOURCE_DIR")) {
    const fs::path candidate = fs::path(source) / "scripts" / "report.py";
    if (fs::exists(candidate)) return candidate;
  }
  std::error_code error;
  fs::path directory = fs::read_symlink("/proc/self/exe", error).parent_path();
  while (!error && !directory.empty()) {
    const fs::path candidate = directory / "scripts" / "report.py";
    if (fs::exists(candidate)) return candidate;
    if (directory == directory.root_path()) break;
    directory = directory.parent_path();
  }
  throw io::InputError("scripts/report.py", 0, 0, "", "not found beside the executable; pass --script");
}

int run_report_script(const ReportScript& options) {
  const fs::path script = find_report_script(options.script);
  std::vector<std::string> arguments{"/usr/bin/python3", script.string(), options.directory.string()};
  if (!options.figure_bodies.empty()) {
    std::string list;
    for (const std::string& body : options.figure_bodies) list += (list.empty() ? "" : ",") + body;
    arguments.push_back("--bodies");
    arguments.push_back(list);
  }
  if (options.saturation_limit) {
    arguments.push_back("--saturation-limit");
    arguments.push_back(statistics::exact_text(*options.saturation_limit));
  }
  std::vector<char*> argv;
  for (std::string& argument : arguments) argv.push_back(argument.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return 127;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return 127;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace breakup::campaign
