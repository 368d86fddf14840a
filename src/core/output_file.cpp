#include "grainpile/core/output_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "grainpile/core/error.hpp"

namespace fs = std::filesystem;

namespace grainpile {

namespace {

[[noreturn]] void fail(const std::string& what, const fs::path& path, int err) {
  throw Error("cannot " + what + " " + path.string() + ": " + std::strerror(err));
}

/// GRAINPILE_FAIL_WRITE=<substring>:<n> (see the header), parsed once.
struct InjectedFailure {
  bool active = false;
  std::string substring;
  unsigned long long n = 0;
  bool andLater = false;  ///< "<n>+": the n-th write and every later one fail (a disk that stays full)
  std::atomic<unsigned long long> count{0};

  InjectedFailure() {
    const char* spec = std::getenv("GRAINPILE_FAIL_WRITE");
    if (spec == nullptr) return;
    const std::string s(spec);
    const auto colon = s.rfind(':');
    if (colon == std::string::npos) return;
    char* end = nullptr;
    std::string number = s.substr(colon + 1);
    if (!number.empty() && number.back() == '+') {
      andLater = true;
      number.pop_back();
    }
    n = std::strtoull(number.c_str(), &end, 10);
    if (number.empty() || *end != '\0' || n == 0) return;
    substring = s.substr(0, colon);
    active = true;
  }

  /// Whether this write to path is the one to fail.
  bool hit(const fs::path& path) {
    if (!active || path.filename().string().find(substring) == std::string::npos) return false;
    const unsigned long long k = ++count;
    return k == n || (andLater && k > n);
  }
};

InjectedFailure& injectedFailure() {
  static InjectedFailure failure;
  return failure;
}

}  // namespace

void writeAllChecked(int fd, const char* data, std::size_t size, const fs::path& path) {
  std::size_t written = 0;
  while (written < size) {
    if (injectedFailure().hit(path)) fail("write", path, ENOSPC);
    const ssize_t n = ::write(fd, data + written, size - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("write", path, errno);
    }
    written += std::size_t(n);
  }
}

void fsyncDirectory(const fs::path& dir) {
  const fs::path d = dir.empty() ? fs::path(".") : dir;
  const int fd = ::open(d.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) fail("open the directory", d, errno);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) fail("fsync the directory", d, err);
}

namespace detail {

CheckedFileBuf::~CheckedFileBuf() {
  try {
    close();
  } catch (...) {
    abandon();
  }
}

void CheckedFileBuf::open(const fs::path& path, bool append) {
  abandon();
  path_ = path;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | (append ? O_APPEND : O_TRUNC), 0644);
  if (fd_ < 0) fail("create", path, errno);
  setp(buffer_, buffer_ + kBufferSize);
}

void CheckedFileBuf::drain() {
  if (fd_ < 0) return;
  const std::size_t n = std::size_t(pptr() - pbase());
  setp(buffer_, buffer_ + kBufferSize);  // the bytes are gone either way: never written twice
  writeAllChecked(fd_, buffer_, n, path_);
}

void CheckedFileBuf::fsync() {
  drain();
  if (fd_ >= 0 && ::fsync(fd_) != 0) fail("fsync", path_, errno);
}

void CheckedFileBuf::close() {
  if (fd_ < 0) return;
  try {
    drain();
  } catch (...) {
    abandon();
    throw;
  }
  const int fd = fd_;
  fd_ = -1;
  setp(nullptr, nullptr);
  if (::close(fd) != 0) fail("close", path_, errno);
}

void CheckedFileBuf::abandon() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  setp(nullptr, nullptr);
}

CheckedFileBuf::int_type CheckedFileBuf::overflow(int_type c) {
  if (fd_ < 0) return traits_type::eof();
  drain();
  if (!traits_type::eq_int_type(c, traits_type::eof())) {
    *pptr() = traits_type::to_char_type(c);
    pbump(1);
  }
  return traits_type::not_eof(c);
}

std::streamsize CheckedFileBuf::xsputn(const char* s, std::streamsize n) {
  if (fd_ < 0) return 0;
  std::streamsize done = 0;
  while (done < n) {
    if (pptr() == epptr()) drain();
    const std::streamsize room = epptr() - pptr();
    const std::streamsize k = std::min(room, n - done);
    std::memcpy(pptr(), s + done, std::size_t(k));
    pbump(int(k));
    done += k;
  }
  return done;
}

int CheckedFileBuf::sync() {
  drain();
  return 0;
}

}  // namespace detail

OutputFile::OutputFile() : std::ostream(nullptr) {
  rdbuf(&buf_);
  exceptions(std::ios::badbit);
}

OutputFile::OutputFile(const fs::path& path, bool append) : OutputFile() { open(path, append); }

OutputFile::~OutputFile() {
  try {
    buf_.close();
  } catch (...) {
    buf_.abandon();
  }
}

void OutputFile::open(const fs::path& path, bool append) {
  buf_.open(path, append);
  clear();
}

void OutputFile::sync() {
  flush();
  buf_.fsync();
}

void OutputFile::close() {
  flush();
  buf_.close();
}

void writeFileAtomically(const fs::path& path, const std::function<void(std::ostream&)>& body) {
  const fs::path tmp = path.string() + ".tmp";
  try {
    OutputFile out(tmp, false);
    body(out);
    out.sync();
    out.close();
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::error_code ignored;
    fs::remove(tmp, ignored);
    fail("rename " + tmp.string() + " to", path, err);
  }
  fsyncDirectory(path.parent_path());
}

}  // namespace grainpile
