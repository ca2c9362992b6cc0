#pragma once
/// Writing the files traytwin makes, so that what an output path names is respected and what is
/// on disk is whole:
/// - nothing yet, or a regular file: the bytes go to a temporary file in the same directory,
///   which is fsync'ed and renamed over the path, then the directory is fsync'ed. A reader, or
///   the machine after a crash, sees the old file or the whole new one; a replaced file keeps
///   its permission bits.
/// - a symbolic link (or a chain of them): the same, done to the file it ends at, which need
///   not exist yet; the link stays a link.
/// - a character device (/dev/null, /dev/stdout on a terminal): written through; it is never
///   created, truncated or replaced.
/// - a FIFO, a socket, a directory or a block device: refused (InputError) without blocking.
/// Every write, fsync, close and rename is checked: a failure throws IoError naming the path and
/// the system's reason, and leaves no temporary file behind.

#include <string>

namespace traytwin {

/// Throws InputError when `path` is empty or names something no output is written to (a FIFO,
/// a socket, a directory, a block device); to check an output path before the work that fills
/// it. Throws IoError when the path cannot be examined (a permission, a symbolic link loop).
void CheckOutputPath(const std::string& path);

/// Writes `bytes` to `path` as described above.
void WriteOutputFile(const std::string& path, const std::string& bytes);

/// A log that records are appended to, each on disk (fdatasync) before Append returns, so that
/// a crash or a full disk cuts it at worst inside its last record. The file is opened with
/// O_APPEND and created when absent (its directory is then fsync'ed); a symbolic link is
/// followed. It must be a regular file: it is read back.
class AppendFile {
 public:
  /// Throws InputError when `path` is not a regular file, IoError when it cannot be opened.
  explicit AppendFile(const std::string& path);
  ~AppendFile();
  AppendFile(const AppendFile&) = delete;
  AppendFile& operator=(const AppendFile&) = delete;

  /// Appends `bytes` and syncs them; throws IoError on a failed or short write or sync, when
  /// part of `bytes` may be on disk (a torn last record).
  void Append(const std::string& bytes);
  /// The descriptor (close-on-exec).
  int fd() const { return fd_; }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace traytwin
