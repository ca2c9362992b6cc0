#include "common/output_file.h"

#include <fcntl.h>
#include <limits.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <filesystem>

#include "common/errors.h"

namespace traytwin {

namespace fs = std::filesystem;

namespace {

std::atomic<unsigned> g_temporaries{0};

const char* KindName(mode_t mode) {
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISREG(mode)) return "a regular file";
  return "not a regular file";
}

[[noreturn]] void Refuse(const std::string& path, mode_t mode) {
  throw InputError(
      path, 0, "",
      std::string("is ") + KindName(mode) +
          "; an output is written to a regular file, a symbolic link to one, or a character "
          "device such as /dev/null");
}

// The file a chain of symbolic links ends at, when that file does not exist yet.
std::string DanglingEnd(const std::string& path) {
  std::string p = path;
  for (int hops = 0; hops < 40; ++hops) {
    struct stat st;
    if (lstat(p.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return p;
    char target[PATH_MAX];
    const ssize_t n = readlink(p.c_str(), target, sizeof target);
    if (n < 0) throw IoError(path, "cannot read the symbolic link " + p, errno);
    const fs::path t(std::string(target, static_cast<size_t>(n)));
    p = t.is_absolute() ? t.string() : (fs::path(p).parent_path() / t).string();
  }
  throw IoError(path, "cannot follow the symbolic link", ELOOP);
}

enum class Kind { kNew, kRegular, kCharDevice };

struct Target {
  Kind kind = Kind::kNew;
  std::string file;  // where the bytes go: the path, or the end of its symbolic links
  mode_t mode = 0;   // a regular file's permission bits
};

Target Examine(const std::string& path) {
  if (path.empty()) throw InputError("", 0, "", "an output path is empty");
  struct stat st;
  if (stat(path.c_str(), &st) == 0) {
    if (S_ISCHR(st.st_mode)) return {Kind::kCharDevice, path, 0};
    if (!S_ISREG(st.st_mode)) Refuse(path, st.st_mode);
    Target t{Kind::kRegular, path, static_cast<mode_t>(st.st_mode & 0777)};
    struct stat link;
    if (lstat(path.c_str(), &link) == 0 && S_ISLNK(link.st_mode)) {
      char* real = realpath(path.c_str(), nullptr);
      if (!real) throw IoError(path, "cannot follow the symbolic link", errno);
      t.file = real;
      std::free(real);
    }
    return t;
  }
  if (errno != ENOENT) throw IoError(path, "cannot examine the output path", errno);
  return {Kind::kNew, DanglingEnd(path), 0};
}

void WriteAll(int fd, const std::string& bytes, const std::string& path, const char* what) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0)
      throw IoError(path,
                    std::string(what) + " (" + std::to_string(done) + " of " +
                        std::to_string(bytes.size()) + " bytes written)",
                    errno);
    done += static_cast<size_t>(n);
  }
}

void Close(int fd, const std::string& path) {
  if (close(fd) != 0 && errno != EINTR) throw IoError(path, "close failed", errno);
}

// Makes a rename or a creation in `dir` durable.
void SyncDirectory(const fs::path& dir, const std::string& path) {
  const std::string d = dir.empty() ? "." : dir.string();
  const int fd = open(d.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw IoError(path, "cannot open its directory to sync it", errno);
  // a file system that cannot sync a directory says EINVAL: there is nothing more to do there
  if (fsync(fd) != 0 && errno != EINVAL) {
    const int error = errno;
    close(fd);
    throw IoError(path, "fsync of its directory failed", error);
  }
  Close(fd, d);
}

// Opens `file` for writing without blocking on a FIFO and checks that it is a regular file or
// a character device as `regular` says: a path that changed kind since it was examined is
// refused, never written.
int OpenChecked(const std::string& file, int flags, const std::string& path, bool regular) {
  const int fd = open(file.c_str(), flags | O_NONBLOCK | O_NOCTTY | O_CLOEXEC, 0666);
  if (fd < 0) {
    if (errno == ENXIO) {
      throw InputError(path, 0, "",
                       "is a FIFO; an output is written to a regular file or a character device");
    }
    throw IoError(path, "cannot open for writing", errno);
  }
  struct stat st;
  if (fstat(fd, &st) != 0) {
    const int error = errno;
    close(fd);
    throw IoError(path, "cannot examine the opened file", error);
  }
  if (regular ? !S_ISREG(st.st_mode) : !S_ISCHR(st.st_mode)) {
    close(fd);
    Refuse(path, st.st_mode);
  }
  const int status_flags = fcntl(fd, F_GETFL);
  if (status_flags < 0 || fcntl(fd, F_SETFL, status_flags & ~O_NONBLOCK) != 0) {
    const int error = errno;
    close(fd);
    throw IoError(path, "cannot set the file's flags", error);
  }
  return fd;
}

void WriteThrough(const std::string& path, const std::string& bytes) {
  const int fd = OpenChecked(path, O_WRONLY, path, false);
  try {
    WriteAll(fd, bytes, path, "cannot write");
  } catch (...) {
    close(fd);
    throw;
  }
  Close(fd, path);
}

void WriteReplacing(const Target& t, const std::string& path, const std::string& bytes) {
  const fs::path file(t.file);
  const fs::path dir = file.parent_path();
  std::string tmp;
  int fd = -1;
  for (int attempt = 0; fd < 0; ++attempt) {
    tmp = (dir / ("." + file.filename().string() + "." + std::to_string(getpid()) + "." +
                  std::to_string(g_temporaries++) + ".tmp"))
              .string();
    fd = open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0 && (errno != EEXIST || attempt > 100)) {
      throw IoError(path,
                    "cannot create a file in " + (dir.empty() ? std::string(".") : dir.string()),
                    errno);
    }
  }
  try {
    WriteAll(fd, bytes, path, "cannot write");
    if (t.kind == Kind::kRegular && fchmod(fd, t.mode) != 0)
      throw IoError(path, "cannot keep its permissions", errno);
    if (fsync(fd) != 0) throw IoError(path, "fsync failed", errno);
    const int closing = fd;
    fd = -1;
    Close(closing, path);
    if (rename(tmp.c_str(), t.file.c_str()) != 0) {
      throw IoError(path, "cannot move the new file into place from " + tmp, errno);
    }
  } catch (...) {
    if (fd >= 0) close(fd);
    unlink(tmp.c_str());
    throw;
  }
  SyncDirectory(dir, path);
}

}  // namespace

void CheckOutputPath(const std::string& path) { Examine(path); }

void WriteOutputFile(const std::string& path, const std::string& bytes) {
  const Target t = Examine(path);
  if (t.kind == Kind::kCharDevice) {
    WriteThrough(path, bytes);
  } else {
    WriteReplacing(t, path, bytes);
  }
}

AppendFile::AppendFile(const std::string& path) : path_(path) {
  struct stat st;
  const bool existed = stat(path.c_str(), &st) == 0;
  if (existed && !S_ISREG(st.st_mode)) {
    throw InputError(path, 0, "",
                     std::string("is ") + KindName(st.st_mode) +
                         "; records are appended to a regular file only");
  }
  fd_ = OpenChecked(path, O_WRONLY | O_APPEND | O_CREAT, path, true);
  if (!existed) {
    try {
      SyncDirectory(fs::path(path).parent_path(), path);
    } catch (...) {
      close(fd_);
      throw;
    }
  }
}

AppendFile::~AppendFile() {
  if (fd_ >= 0) close(fd_);
}

void AppendFile::Append(const std::string& bytes) {
  WriteAll(fd_, bytes, path_, "cannot append");
  if (fdatasync(fd_) != 0) throw IoError(path_, "fdatasync failed", errno);
}

}  // namespace traytwin
