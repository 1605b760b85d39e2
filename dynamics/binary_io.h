#pragma once
// Little helpers for the binary checkpoint format: raw native-endian values, checked reads.
// A checkpoint is read back by the same build on the same machine kind.

#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace fetalsim::dynamics::io {

template <class T>
void write(std::ostream& os, const T& v) {
  os.write(reinterpret_cast<const char*>(&v), sizeof(T));
}

template <class T>
T read(std::istream& is) {
  T v{};
  is.read(reinterpret_cast<char*>(&v), sizeof(T));
  if (!is) throw std::runtime_error("checkpoint truncated");
  return v;
}

inline void writeArray(std::ostream& os, const double* p, std::size_t n) {
  os.write(reinterpret_cast<const char*>(p), static_cast<std::streamsize>(n * sizeof(double)));
}

inline void readArray(std::istream& is, double* p, std::size_t n) {
  is.read(reinterpret_cast<char*>(p), static_cast<std::streamsize>(n * sizeof(double)));
  if (!is) throw std::runtime_error("checkpoint truncated");
}

inline void writeVector(std::ostream& os, const std::vector<double>& v) {
  write(os, static_cast<std::uint64_t>(v.size()));
  writeArray(os, v.data(), v.size());
}

inline std::vector<double> readVector(std::istream& is) {
  const auto n = read<std::uint64_t>(is);
  if (n > (1ull << 34)) throw std::runtime_error("checkpoint corrupt (vector size)");
  std::vector<double> v(n);
  readArray(is, v.data(), n);
  return v;
}

inline void writeString(std::ostream& os, const std::string& s) {
  write(os, static_cast<std::uint64_t>(s.size()));
  os.write(s.data(), static_cast<std::streamsize>(s.size()));
}

inline std::string readString(std::istream& is) {
  const auto n = read<std::uint64_t>(is);
  if (n > (1ull << 30)) throw std::runtime_error("checkpoint corrupt (string size)");
  std::string s(n, '\0');
  is.read(s.data(), static_cast<std::streamsize>(n));
  if (!is) throw std::runtime_error("checkpoint truncated");
  return s;
}

}  // namespace fetalsim::dynamics::io
