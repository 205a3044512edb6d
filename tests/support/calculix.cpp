#include "tests/support/calculix.h"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace shimmy::test {

std::vector<double> read_ccx_frequencies(const std::filesystem::path& dat) {
  std::ifstream in(dat);
  if (!in) throw std::runtime_error("cannot open " + dat.string());
  std::string line;
  std::vector<double> out;
  bool in_table = false;
  while (std::getline(in, line)) {
    if (line.find("E I G E N V A L U E   O U T P U T") != std::string::npos) {
      in_table = true;
      out.clear();
      continue;
    }
    if (!in_table) continue;
    std::istringstream fields(line);
    int mode = 0;
    double eigenvalue = 0, omega = 0, cycles = 0, imag = 0;
    if (fields >> mode >> eigenvalue >> omega >> cycles >> imag) {
      out.push_back(cycles);
    } else if (!out.empty()) {
      break;
    }
  }
  return out;
}

std::filesystem::path fresh_directory(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("shimmy-test-" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  if (status == -1) return -1;
  return WEXITSTATUS(status);
}

}  // namespace shimmy::test
