// The mrnav command-line program (placeholder entry point until the runner lands).
#include <cstdio>

#include "mrnav/sim/version.hpp"

int main() {
  std::printf("mrnav %s\n", mrnav::sim::version());
  return 0;
}
