#include <iostream>
#include <string>

#include "campaign/campaign.hpp"

namespace breakup::campaign {

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: breakup <run|inspect|aero> ...\n";
    return 2;
  }
  std::cerr << "breakup: unknown subcommand '" << argv[1] << "'\n";
  return 2;
}

}  // namespace breakup::campaign
