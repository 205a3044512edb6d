#include "io/atomic_output.h"

#include "io/error.h"

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <climits>
#include <csignal>
#include <cstring>
#include <fstream>
#include <mutex>
#include <optional>
#include <system_error>
#include <vector>

namespace shimmy::io {
namespace {

// The temporary files being written, for the SIGINT/SIGTERM/SIGHUP handler to remove: a
// fixed table of C strings (the handler may only call async-signal-safe functions).
constexpr int k_slots = 64;
constexpr std::size_t k_path_max = 4096;
char g_temporaries[k_slots][k_path_max];
std::atomic<bool> g_claimed[k_slots];  // the slot belongs to a writer
std::atomic<bool> g_in_use[k_slots];   // its name is complete: the handler may remove it
std::once_flag g_handlers_installed;

extern "C" void remove_temporaries_and_die(int sig) {
  for (int k = 0; k < k_slots; ++k)
    if (g_in_use[k].load()) ::unlink(g_temporaries[k]);
  ::raise(sig);  // SA_RESETHAND: the default action now ends the process with this signal
}

void install_handlers() {
  struct sigaction sa {};
  sa.sa_handler = remove_temporaries_and_die;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    // Leave a signal alone that someone chose to ignore (nohup) or handles already.
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_DFL) ::sigaction(sig, &sa, nullptr);
  }
}

/// A slot holding `path` for the handler, or -1 (no free slot, or a path too long: the
/// file is then only removed on the normal error paths).
int register_temporary(const std::filesystem::path& path) {
  std::call_once(g_handlers_installed, install_handlers);
  const std::string text = path.string();
  if (text.size() + 1 > k_path_max) return -1;
  for (int k = 0; k < k_slots; ++k) {
    bool expected = false;
    if (!g_claimed[k].compare_exchange_strong(expected, true)) continue;
    std::memcpy(g_temporaries[k], text.c_str(), text.size() + 1);
    g_in_use[k] = true;
    return k;
  }
  return -1;
}

void unregister_temporary(int slot) {
  if (slot < 0) return;
  g_in_use[slot] = false;
  g_claimed[slot] = false;
}

// The files this run reads (note_input), absolute.
std::mutex g_inputs_mutex;
std::vector<std::filesystem::path> g_inputs;

/// The input of this run that `path` is (the same file, by any name or link), if any.
std::optional<std::filesystem::path> input_at(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return std::nullopt;
  const std::scoped_lock lock(g_inputs_mutex);
  for (const auto& input : g_inputs)
    if (std::filesystem::equivalent(path, input, ec) && !ec) return input;
  return std::nullopt;
}

void refuse_input(const std::filesystem::path& path, const std::string& named) {
  if (const auto input = input_at(path))
    throw input_error(
        "{}: is the input file {} of this run: writing there would destroy it (expected another output path)", named,
        input->string());
}

}  // namespace

std::string not_an_input_file(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  switch (status.type()) {
    case fs::file_type::regular:
      return "";
    case fs::file_type::not_found:
      return "no such file";
    case fs::file_type::directory:
      return "a directory, not a file";
    case fs::file_type::fifo:
      return "a FIFO (named pipe), not a regular file";
    case fs::file_type::socket:
      return "a socket, not a regular file";
    case fs::file_type::block:
    case fs::file_type::character:
      return "a device, not a regular file";
    default:
      return ec ? fmt::format("cannot be read ({})", ec.message()) : "not a regular file";
  }
}

void note_input(const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::path absolute = std::filesystem::absolute(path, ec);
  if (ec) absolute = path;
  const std::scoped_lock lock(g_inputs_mutex);
  if (std::find(g_inputs.begin(), g_inputs.end(), absolute) == g_inputs.end()) g_inputs.push_back(std::move(absolute));
}

namespace {
/// One spelling of a path for comparing outputs: absolute and lexically normal.
std::filesystem::path spelled_once(const std::filesystem::path& path) {
  std::error_code ec;
  const std::filesystem::path a = std::filesystem::absolute(path, ec);
  return (ec ? path : a).lexically_normal();
}
}  // namespace

void check_distinct_outputs(const std::vector<std::pair<std::filesystem::path, std::string>>& outputs) {
  for (std::size_t k = 0; k < outputs.size(); ++k)
    for (std::size_t l = 0; l < k; ++l) {
      std::error_code ec;
      const bool same = spelled_once(outputs[k].first) == spelled_once(outputs[l].first) ||
                        std::filesystem::equivalent(outputs[k].first, outputs[l].first, ec);
      if (same)
        throw input_error("{} {} and {} {} are the same file: expected a path of its own for each output",
                          outputs[l].second, outputs[l].first.string(), outputs[k].second, outputs[k].first.string());
    }
}

void check_output_path(const std::filesystem::path& path, std::string_view option) {
  const std::string named = option.empty() ? path.string() : fmt::format("{} {}", option, path.string());
  if (path.empty()) throw input_error("{}: empty output path", option.empty() ? "output" : std::string(option));
  const auto dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    if (std::filesystem::exists(dir, ec))
      throw input_error("{}: '{}' is a file, where the output's directory was expected", named, dir.string());
    throw input_error("{}: the output directory '{}' does not exist (create it first)", named, dir.string());
  }
  if (std::filesystem::is_directory(path, ec))
    throw input_error("{}: is a directory, expected an output file path", named);
  // Found before the work, not when the file is created after it (a read-only folder had
  // failed after the whole reduction, naming the hidden temporary file).
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    throw input_error("{}: the output directory '{}' is not writable ({}); expected a folder this user may write in",
                      named, dir.string(), std::strerror(errno));
  if (const auto name = path.filename().string(); name.size() + 24 > NAME_MAX)
    throw input_error(
        "{}: the file name is {} bytes long; expected at most {} (the file system's limit, less its "
        "temporary name's extra bytes)",
        named, name.size(), NAME_MAX - 24);
  refuse_input(path, named);
}

AtomicOutput::AtomicOutput(std::filesystem::path final_path) : final_(std::move(final_path)) {
  check_output_path(final_, "");
  const auto dir = final_.has_parent_path() ? final_.parent_path() : std::filesystem::path(".");
  // fmt rather than "." + string: GCC 12's -Wrestrict misfires on that at -O3 (PR 105329).
  temp_ = dir / fmt::format(".{}.tmp-{}", final_.filename().string(), ::getpid());
  slot_ = register_temporary(temp_);
}

AtomicOutput::~AtomicOutput() {
  unregister_temporary(slot_);
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(temp_, ec);  // best effort: never throw from a destructor
  }
}

void AtomicOutput::commit() {
  refuse_input(final_, final_.string());  // an input read after the output was registered
  std::error_code ec;
  std::filesystem::rename(temp_, final_, ec);
  if (!ec) {
    unregister_temporary(slot_);
    slot_ = -1;
  }
  if (ec) {
    throw OutputError(fmt::format("{}: cannot move the finished output into place: {}", final_.string(), ec.message()));
  }
  committed_ = true;
}

const std::filesystem::path& OutputSet::add(const std::filesystem::path& final_path) {
  for (const auto& o : outputs_)
    if (spelled_once(o->final_path()) == spelled_once(final_path))
      throw input_error("{}: two outputs of this run have the same path", final_path.string());
  outputs_.push_back(std::make_unique<AtomicOutput>(final_path));
  return outputs_.back()->temp_path();
}

void OutputSet::commit() {
  // Every output checked before the first rename: an input among them leaves none in place.
  for (const auto& o : outputs_) refuse_input(o->final_path(), o->final_path().string());
  for (auto& o : outputs_) o->commit();
}

void write_text_file(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write) {
  std::ofstream f(path);
  if (!f) throw OutputError(fmt::format("{}: cannot open for writing", path.string()));
  write(f);
  f.close();
  if (!f) throw OutputError(fmt::format("{}: writing failed (disk full?)", path.string()));
}

void write_text_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write) {
  AtomicOutput out(path);
  write_text_file(out.temp_path(), write);
  out.commit();
}

}  // namespace shimmy::io
