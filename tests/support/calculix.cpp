#include "tests/support/calculix.h"

#include <unistd.h>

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

namespace {
/// This process's folders: ctest runs test processes side by side, and two of them that
/// asked for the same name must not share (or delete) one folder. Removed at exit unless
/// SHIMMY_KEEP_TEST_FILES is set.
std::filesystem::path process_root() {
  static const std::filesystem::path root = [] {
    const auto r = std::filesystem::temp_directory_path() / ("shimmy-test-" + std::to_string(::getpid()));
    std::filesystem::remove_all(r);
    std::filesystem::create_directories(r);
    if (!std::getenv("SHIMMY_KEEP_TEST_FILES"))
      std::atexit([] {
        std::error_code ignored;
        std::filesystem::remove_all(
            std::filesystem::temp_directory_path() / ("shimmy-test-" + std::to_string(::getpid())), ignored);
      });
    return r;
  }();
  return root;
}
}  // namespace

std::filesystem::path fresh_directory(const std::string& name) {
  const auto dir = process_root() / name;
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
