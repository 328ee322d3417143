#pragma once
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace tvcast {

// Plain-data images of the store's files (host byte order; the store is versioned by
// BlockStore::kEncoderVersion and rebuilt when that changes).
struct ByteWriter {
  std::vector<std::uint8_t> out;
  template <class T> void pod(const T& v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    out.insert(out.end(), p, p + sizeof(T));
  }
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    out.insert(out.end(), p, p + n);
  }
  template <class T, class A> void array(const std::vector<T, A>& v) {
    pod(std::uint64_t(v.size()));
    bytes(v.data(), v.size() * sizeof(T));
  }
};

// Reads what ByteWriter wrote; std::runtime_error "<what> ends early" when the bytes run out.
struct ByteReader {
  std::span<const std::uint8_t> in;
  std::string what;
  std::size_t at = 0;
  void need(std::size_t n) const {
    if (n > in.size() - at) throw std::runtime_error(what + " ends early");
  }
  template <class T> T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, in.data() + at, sizeof(T));
    at += sizeof(T);
    return v;
  }
  const std::uint8_t* bytes(std::size_t n) {
    need(n);
    const std::uint8_t* p = in.data() + at;
    at += n;
    return p;
  }
  // An array of at most `limit` elements.
  template <class T, class A> void array(std::vector<T, A>& v, std::size_t limit) {
    const std::uint64_t n = pod<std::uint64_t>();
    if (n > limit) throw std::runtime_error(what + " has an array longer than its grid allows");
    need(std::size_t(n) * sizeof(T));
    v.resize(std::size_t(n));
    if (n) std::memcpy(v.data(), in.data() + at, std::size_t(n) * sizeof(T));
    at += std::size_t(n) * sizeof(T);
  }
  bool done() const { return at == in.size(); }
};

}  // namespace tvcast
