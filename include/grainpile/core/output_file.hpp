#pragma once
/**
 * The one way grainpile writes a file: every write, flush, fsync, rename and close is
 * checked, and a failure throws Error "cannot <what> <path>: <strerror>". A run's tables,
 * log, state files, snapshots, summary.json and checkpoints all go through it.
 *
 * Test hook: the environment variable GRAINPILE_FAIL_WRITE=<substring>:<n>, read once, makes
 * the n-th write(2) (counting from 1) to a file whose name contains <substring> fail with
 * ENOSPC, once (with "<n>+", that one and every later one: a disk that stays full); an empty
 * substring counts every write. Documented in docs/user-guide.md.
 */
#include <cstddef>
#include <filesystem>
#include <functional>
#include <ostream>
#include <streambuf>
#include <string>
#include <string_view>

namespace grainpile {

/// Writes all of data to fd (retrying short writes and EINTR). @throws Error naming path
void writeAllChecked(int fd, const char* data, std::size_t size, const std::filesystem::path& path);
/// fsync of a directory (the one a rename happened in). @throws Error naming it
void fsyncDirectory(const std::filesystem::path& dir);

namespace detail {
/// A buffered streambuf over a file descriptor whose every write is checked.
class CheckedFileBuf final : public std::streambuf {
 public:
  CheckedFileBuf() = default;
  CheckedFileBuf(const CheckedFileBuf&) = delete;
  CheckedFileBuf& operator=(const CheckedFileBuf&) = delete;
  ~CheckedFileBuf() override;
  void open(const std::filesystem::path& path, bool append);
  bool isOpen() const { return fd_ >= 0; }
  void drain();
  void fsync();
  void close();
  void abandon() noexcept;
  const std::filesystem::path& path() const { return path_; }

 protected:
  int_type overflow(int_type c) override;
  std::streamsize xsputn(const char* s, std::streamsize n) override;
  int sync() override;

 private:
  static constexpr std::size_t kBufferSize = 1 << 16;
  int fd_ = -1;
  std::filesystem::path path_;
  char buffer_[kBufferSize];
};
}  // namespace detail

/**
 * A file written through an std::ostream. Formatting is the ostream's; the bytes go to
 * disk through writeAllChecked when the buffer fills, at flush(), sync() and close(). A
 * failure throws Error from the operation that hit it (the stream has badbit in its
 * exceptions); the destructor closes without throwing (call close() to see errors).
 */
class OutputFile final : public std::ostream {
 public:
  OutputFile();
  /// @throws Error when the file cannot be created
  OutputFile(const std::filesystem::path& path, bool append);
  ~OutputFile() override;
  /// Creates (truncates) or, with append, opens path for appending. @throws Error
  void open(const std::filesystem::path& path, bool append);
  bool isOpen() const { return buf_.isOpen(); }
  /// Writes the buffer out and fsyncs the file. @throws Error
  void sync();
  /// Writes the buffer out and closes the file. @throws Error
  void close();
  /// Closes without writing the buffer and without throwing (after a failure).
  void abandon() noexcept { buf_.abandon(); }
  const std::filesystem::path& path() const { return buf_.path(); }

 private:
  detail::CheckedFileBuf buf_;
};

/**
 * Writes path atomically: body fills path + ".tmp", which is written, fsync'ed and closed;
 * it is renamed to path and the directory fsync'ed. A failure removes the temporary file and
 * leaves a previous path as it was.
 * @throws Error naming the file and the error
 */
void writeFileAtomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& body);

}  // namespace grainpile
