#pragma once
// FNV-1a 64-bit: a fast, stable content hash for cache keys (not for security).

#include <cstddef>
#include <cstdint>
#include <string>

namespace monotag {

class Fnv1aHash {
 public:
  void Add(const void* data, size_t size) {
    const auto* bytes = static_cast<const uint8_t*>(data);
    for (size_t i = 0; i < size; ++i) {
      state_ ^= bytes[i];
      state_ *= 1099511628211ull;
    }
  }
  void Add(const std::string& text) { Add(text.data(), text.size()); }
  uint64_t value() const { return state_; }
  std::string hex() const {
    static const char* kDigits = "0123456789abcdef";
    std::string out(16, '0');
    for (int i = 0; i < 16; ++i) out[15 - i] = kDigits[(state_ >> (4 * i)) & 0xf];
    return out;
  }

 private:
  uint64_t state_ = 14695981039346656037ull;
};

}  // namespace monotag
