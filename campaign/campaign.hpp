#pragma once
// breakup::campaign: the command line and, later, the campaign driver.

namespace breakup::campaign {

/// Entry point of the `breakup` executable. Returns the process exit code:
/// 0 success, 1 a run ended with a failure status, 2 bad input (nothing written).
int main(int argc, char** argv);

}  // namespace breakup::campaign
