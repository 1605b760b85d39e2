#pragma once
// The benchmarks' command lines: positional arguments and repeated `--set key=value`.
#include <string>
#include <vector>

namespace fetalsim::bench {

struct Args {
  std::vector<std::string> positional, sets;
};

inline Args parseArgs(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--set" && i + 1 < argc)
      a.sets.push_back(argv[++i]);
    else
      a.positional.push_back(argv[i]);
  }
  return a;
}

}  // namespace fetalsim::bench
