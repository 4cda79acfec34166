#pragma once
// breakup::campaign: the `breakup` command line, the campaign driver (campaign/farm.hpp) with its local and
// MPI backends, and the run of scripts/report.py.
#include <string>

namespace breakup::campaign {

/// Entry point of the `breakup` executable. Returns the process exit code:
/// 0 success, 1 a run ended with a failure status, 2 bad input or usage (nothing written).
int main(int argc, char** argv);

/// "<project version>+<git commit>" of this build, stored with every result.
std::string version();

}  // namespace breakup::campaign
