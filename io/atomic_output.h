#pragma once
#include <filesystem>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace shimmy::io {

/// Records that this run reads `path` (the readers of TOML, HDF5 and mesh files call it): an
/// output is then refused where it is that same file, under any name (`check_output_path`).
void note_input(const std::filesystem::path& path);

/// Why `path` cannot be read as an input file, in a few words ("no such file", "a
/// directory", "a FIFO (named pipe), not a regular file", ...); empty for a regular file.
/// A named pipe given as a part's geometry had been "does not exist".
[[nodiscard]] std::string not_an_input_file(const std::filesystem::path& path);

/// Checks, before any work, that `path` can become an output file: its directory exists,
/// it is not itself a directory, and it is not a file this run reads (note_input): the
/// output's rename would replace that input, and a stage whose -o names its own input
/// (`shimmy-reduce part.fe.h5 -o part.fe.h5`) would destroy it. InputError naming `option`
/// (e.g. "-o") otherwise, so a stage refuses a wrong output path in the same words before
/// meshing, not after.
void check_output_path(const std::filesystem::path& path, std::string_view option);

/// Checks, before any work, that no two of a run's outputs are one file (by any spelling
/// of the path): each is given with what names it ("-o", "--table", "the view beside -o").
/// Two outputs on one path had the second rename fail after the work, leaving the first.
void check_distinct_outputs(const std::vector<std::pair<std::filesystem::path, std::string>>& outputs);

/// An output file that appears only when complete: the writer fills `temp_path()`, then
/// `commit()` renames it onto `final_path()` (atomic on POSIX within one file system).
/// If the object is destroyed without commit (an exception, a failed stage), the
/// temporary file is removed, so a failed or interrupted stage leaves no half file; on
/// SIGINT, SIGTERM or SIGHUP a handler removes every temporary file being written before
/// the process ends with that signal.
class AtomicOutput {
 public:
  explicit AtomicOutput(std::filesystem::path final_path);
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  ~AtomicOutput();

  [[nodiscard]] const std::filesystem::path& temp_path() const { return temp_; }
  [[nodiscard]] const std::filesystem::path& final_path() const { return final_; }

  /// Renames the temporary file into place. Throws InputError if that fails.
  void commit();

 private:
  std::filesystem::path final_;
  std::filesystem::path temp_;
  bool committed_ = false;
  int slot_ = -1;  // in the signal handler's table of temporaries
};

/// Several output files that appear together: each is written to its own temporary file,
/// and commit() renames them into place only when every one is complete. An error or a
/// signal before commit leaves none of them (and the previous set, if any, whole); the
/// renames follow each other within microseconds.
class OutputSet {
 public:
  /// Registers `final_path` (checked like AtomicOutput's) and returns the temporary path
  /// to write it to.
  const std::filesystem::path& add(const std::filesystem::path& final_path);
  void commit();

 private:
  std::vector<std::unique_ptr<AtomicOutput>> outputs_;
};

/// Writes a text file through `write`, checking the stream: a full disk or a failed write
/// is an OutputError naming `path`, not a silent short file.
void write_text_file(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);

/// write_text_file through an AtomicOutput: the file appears only when complete.
void write_text_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);

}  // namespace shimmy::io
