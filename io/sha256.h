#pragma once
#include <filesystem>
#include <string>
#include <string_view>

namespace shimmy::io {

/// SHA-256 of a file's bytes as 64 lowercase hex digits (Nettle).
/// Throws InputError when the file cannot be read.
[[nodiscard]] std::string sha256_file(const std::filesystem::path& path);

/// SHA-256 of a byte string as 64 lowercase hex digits.
[[nodiscard]] std::string sha256_bytes(std::string_view bytes);

}  // namespace shimmy::io
