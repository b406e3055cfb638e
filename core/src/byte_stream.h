#pragma once
// Little-endian binary encoding for the Atlas file: a writer that appends to a string and a
// reader that never reads past its end. The reader is fed untrusted bytes: every read is
// bounds-checked and every count is checked against the bytes left before anything is
// allocated for it, so a damaged file becomes an IoError, never a crash or a huge allocation.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>

#include "monotag/core/errors.h"

namespace monotag {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the Atlas file is written in the host's byte order");

class ByteWriter {
 public:
  template <typename T>
  void Put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void PutBytes(const void* data, size_t size) { bytes_.append(static_cast<const char*>(data), size); }
  void PutString(const std::string& text) {
    Put<uint64_t>(text.size());
    bytes_.append(text);
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

class ByteReader {
 public:
  // `what_file` names the file in every error.
  // Reads data[start, size); offsets in errors count from data.
  ByteReader(const char* data, size_t size, size_t start, std::string what_file)
      : data_(data), size_(size), offset_(start), what_file_(std::move(what_file)) {}

  template <typename T>
  T Get(const char* what) {
    static_assert(std::is_trivially_copyable_v<T>);
    Need(sizeof(T), what);
    T value;
    std::memcpy(&value, data_ + offset_, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }
  // A double that must be finite (poses, positions, pixels).
  double GetFinite(const char* what) {
    const double value = Get<double>(what);
    if (!std::isfinite(value)) Fail(std::string(what) + " is not finite");
    return value;
  }
  void GetBytes(void* out, size_t size, const char* what) {
    Need(size, what);
    std::memcpy(out, data_ + offset_, size);
    offset_ += size;
  }
  // A count of elements of at least `min_element_bytes` each: refused when the bytes left
  // cannot hold that many.
  size_t GetCount(size_t min_element_bytes, const char* what) {
    const uint64_t count = Get<uint64_t>(what);
    if (min_element_bytes > 0 && count > (size_ - offset_) / min_element_bytes)
      Fail(std::string(what) + " says " + std::to_string(count) + " entries, more than the " +
           std::to_string(size_ - offset_) + " bytes left can hold");
    return static_cast<size_t>(count);
  }
  std::string GetString(const char* what) {
    const size_t size = GetCount(1, what);
    std::string text(data_ + offset_, size);
    offset_ += size;
    return text;
  }
  size_t offset() const { return offset_; }
  bool at_end() const { return offset_ == size_; }
  [[noreturn]] void Fail(const std::string& why) const {
    throw IoError("atlas file '" + what_file_ + "' is damaged at byte " + std::to_string(offset_) + ": " + why);
  }

 private:
  void Need(size_t bytes, const char* what) const {
    if (bytes > size_ - offset_) Fail(std::string("it ends inside ") + what);
  }

  const char* data_;
  size_t size_;
  size_t offset_;
  std::string what_file_;
};

}  // namespace monotag
