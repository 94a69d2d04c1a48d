// Little helpers for versioned binary files (checkpoints, datasets).
//
// Values are written in the machine's byte order: files move between
// x86-64 Linux machines, not across architectures.
#pragma once

#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace sarad {

// Thrown by the readers on a short or malformed stream.
class CorruptData : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

template <typename T>
void write_pod(std::ostream& out, const T& value) {
  static_assert(std::is_trivially_copyable_v<T>);
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}

template <typename T>
T read_pod(std::istream& in) {
  static_assert(std::is_trivially_copyable_v<T>);
  T value;
  if (!in.read(reinterpret_cast<char*>(&value), sizeof(T))) throw CorruptData("truncated data");
  return value;
}

template <typename T>
void write_vector(std::ostream& out, const std::vector<T>& v) {
  write_pod<uint64_t>(out, v.size());
  if (!v.empty()) out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
}

// REQUIRES: the stored size is at most `max_size` (guards against garbage).
template <typename T>
std::vector<T> read_vector(std::istream& in, uint64_t max_size) {
  const uint64_t size = read_pod<uint64_t>(in);
  if (size > max_size) throw CorruptData("implausible array size " + std::to_string(size));
  std::vector<T> v(size);
  if (size && !in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(size * sizeof(T))))
    throw CorruptData("truncated array");
  return v;
}

inline void write_string(std::ostream& out, const std::string& s) {
  write_vector(out, std::vector<char>(s.begin(), s.end()));
}

inline std::string read_string(std::istream& in, uint64_t max_size = 1ULL << 32) {
  const auto chars = read_vector<char>(in, max_size);
  return std::string(chars.begin(), chars.end());
}

}  // namespace sarad
