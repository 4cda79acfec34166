// The `breakup` command: one binary, subcommands (see campaign/cli.cpp).
#include "campaign/campaign.hpp"

int main(int argc, char** argv) {
  return breakup::campaign::main(argc, argv);
}
