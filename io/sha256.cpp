#include "io/sha256.h"

#include "io/error.h"

#include <nettle/sha2.h>

#include <array>
#include <fstream>

namespace shimmy::io {
namespace {

// Nettle's SHA-256: a plain context, no library initialisation. OpenSSL's EVP digests cost
// every stage about 5 ms of start-up (its relocations and the providers it loads) for the
// one hash the provenance needs.
class Sha256 {
 public:
  Sha256() { sha256_init(&ctx_); }
  void update(const void* data, std::size_t size) { sha256_update(&ctx_, size, static_cast<const uint8_t*>(data)); }
  std::string hex() {
    std::array<uint8_t, SHA256_DIGEST_SIZE> digest{};
    sha256_digest(&ctx_, digest.size(), digest.data());
    static constexpr char k_hex[] = "0123456789abcdef";
    std::string out;
    out.reserve(2 * digest.size());
    for (const uint8_t b : digest) {
      out.push_back(k_hex[b >> 4]);
      out.push_back(k_hex[b & 0xF]);
    }
    return out;
  }

 private:
  sha256_ctx ctx_{};
};

}  // namespace

std::string sha256_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw input_error("{}: cannot open file to compute its SHA-256", path.string());
  Sha256 hash;
  std::array<char, 1 << 16> buffer{};
  while (in) {
    in.read(buffer.data(), buffer.size());
    const auto n = in.gcount();
    if (n > 0) hash.update(buffer.data(), static_cast<std::size_t>(n));
  }
  if (in.bad()) throw input_error("{}: read error while computing its SHA-256", path.string());
  return hash.hex();
}

std::string sha256_bytes(std::string_view bytes) {
  Sha256 hash;
  hash.update(bytes.data(), bytes.size());
  return hash.hex();
}

}  // namespace shimmy::io
