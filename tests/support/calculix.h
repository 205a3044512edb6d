#pragma once
// Test support: running Debian's CalculiX (ccx) and reading its eigenvalue output.

#include <filesystem>
#include <string>
#include <vector>

namespace shimmy::test {

/// Frequencies [cycles/time] from the "E I G E N V A L U E   O U T P U T" table of a .dat file.
std::vector<double> read_ccx_frequencies(const std::filesystem::path& dat);

/// A fresh, empty temporary directory for one test, private to this process (removed when
/// it exits, unless SHIMMY_KEEP_TEST_FILES is set).
std::filesystem::path fresh_directory(const std::string& name);

/// Runs a shell command; returns its exit status.
int run(const std::string& command);

}  // namespace shimmy::test
