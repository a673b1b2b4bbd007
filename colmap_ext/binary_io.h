#pragma once
// Little-endian binary reading and writing for COLMAP's model files
// (internal to colmap_ext).
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "colmap_ext/util/error.h"

namespace deepaat::binary {

inline std::string ReadWholeFile(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw Error(path + ": cannot open model file");
  std::ostringstream stream;
  stream << file.rdbuf();
  if (file.bad()) throw Error(path + ": read error");
  return stream.str();
}

inline void WriteWholeFile(const std::string& path, const std::string& bytes) {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) throw Error(path + ": cannot create model file");
  file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  file.close();
  if (!file) throw Error(path + ": write failed");
}

// Little-endian reader over a file's bytes with bounds checks (x86/ARM
// hosts are little-endian, as COLMAP's files).
class BinaryReader {
 public:
  BinaryReader(const std::string& path, const std::string& bytes) : path_(path), bytes_(bytes) {}

  template <typename T>
  T Read() {
    T value;
    Need(sizeof(T));
    std::memcpy(&value, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  std::string ReadString() {  // null-terminated
    const size_t end = bytes_.find('\0', pos_);
    if (end == std::string::npos) Fail("unterminated string");
    std::string text = bytes_.substr(pos_, end - pos_);
    pos_ = end + 1;
    return text;
  }
  // A count of items of `item_size` bytes that must fit in the rest.
  uint64_t ReadCount(size_t item_size) {
    const uint64_t count = Read<uint64_t>();
    if (item_size > 0 && count > (bytes_.size() - pos_) / item_size) {
      Fail("count " + std::to_string(count) + " exceeds the file size");
    }
    return count;
  }
  void ExpectEnd() const {
    if (pos_ != bytes_.size()) Fail("unexpected trailing bytes");
  }
  [[noreturn]] void Fail(const std::string& what) const {
    throw Error(path_ + ": corrupt model file at byte " + std::to_string(pos_) + ": " + what);
  }

 private:
  void Need(size_t n) const {
    if (bytes_.size() - pos_ < n) Fail("truncated");
  }

  const std::string& path_;
  const std::string& bytes_;
  size_t pos_ = 0;
};

template <typename T>
inline void Append(std::string* out, T value) {
  out->append(reinterpret_cast<const char*>(&value), sizeof(T));
}

}  // namespace deepaat::binary
