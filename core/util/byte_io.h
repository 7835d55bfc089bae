// Little helpers to write and read the bundle's binary files: plain-old-data values (also
// Eigen fixed-size vectors, which are plain arrays) and vectors of them, appended to a string;
// reads are bounds-checked so a truncated or foreign file is reported (DataLoss), never read past
// its end.
#ifndef COVPLAN_CORE_UTIL_BYTE_IO_H_
#define COVPLAN_CORE_UTIL_BYTE_IO_H_

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace covplan {

class ByteWriter {
 public:
  template <typename T>
  void Put(const T& value) {
    out_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  template <typename T>
  void PutVector(const std::vector<T>& values) {
    Put<uint64_t>(values.size());
    if (!values.empty()) {
      out_.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
    }
  }
  void PutString(std::string_view s) {
    Put<uint64_t>(s.size());
    out_.append(s);
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

class ByteReader {
 public:
  explicit ByteReader(std::string_view bytes) : in_(bytes) {}

  template <typename T>
  bool Get(T& value) {
    if (in_.size() - pos_ < sizeof(T)) return false;
    std::memcpy(static_cast<void*>(&value), in_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  template <typename T>
  bool GetVector(std::vector<T>& values) {
    uint64_t n = 0;
    if (!Get(n) || n > (in_.size() - pos_) / sizeof(T)) return false;
    values.resize(n);
    // An empty vector's data() may be null, and memcpy from or to null is undefined even for
    // 0 bytes.
    if (n > 0) std::memcpy(static_cast<void*>(values.data()), in_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
    return true;
  }
  bool GetString(std::string& s) {
    uint64_t n = 0;
    if (!Get(n) || n > in_.size() - pos_) return false;
    s.assign(in_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  bool AtEnd() const { return pos_ == in_.size(); }

 private:
  std::string_view in_;
  size_t pos_ = 0;
};

}  // namespace covplan

#endif  // COVPLAN_CORE_UTIL_BYTE_IO_H_
