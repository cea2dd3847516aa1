#include "base/io/output_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <vector>

namespace armenv {

namespace {

namespace fs = std::filesystem;

// permission bits of a new file: 0666 minus the process umask
mode_t NewFileMode() {
  const mode_t mask = umask(0);
  umask(mask);
  return 0666 & ~mask;
}

}  // namespace

std::string CheckReplaceableOutput(const std::string& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) return "";  // not there yet (or a dangling link)
  if (S_ISREG(st.st_mode)) return "";
  const char* kind = S_ISDIR(st.st_mode)    ? "a directory"
                     : S_ISFIFO(st.st_mode) ? "a FIFO"
                     : S_ISCHR(st.st_mode)  ? "a character device"
                     : S_ISBLK(st.st_mode)  ? "a block device"
                     : S_ISSOCK(st.st_mode) ? "a socket"
                                            : "a special file";
  return std::string("is ") + kind + ", not a regular file";
}

AtomicOutputFile::AtomicOutputFile(const std::string& target) : target_(target) {
  if (std::string e = CheckReplaceableOutput(target); !e.empty()) {
    throw std::invalid_argument(target + " " + e);
  }
  // a symlink is kept: the file it points to is the one replaced
  std::error_code ec;
  if (fs::is_symlink(target, ec)) {
    const fs::path resolved = fs::weakly_canonical(target, ec);
    if (!ec) target_ = resolved.string();
  }
  const fs::path t(target_);
  const fs::path dir = t.has_parent_path() ? t.parent_path() : fs::path(".");
  std::string pattern = (dir / ("." + t.filename().string() + ".tmp.XXXXXX")).string();
  std::vector<char> name(pattern.begin(), pattern.end());
  name.push_back('\0');
  const int fd = mkostemp(name.data(), O_CLOEXEC);
  if (fd < 0) {
    throw std::runtime_error("cannot create a temporary file beside " + target + ": " +
                             std::strerror(errno));
  }
  temp_ = name.data();
  // the old file's permission bits, else those of a new file
  struct stat st {};
  const mode_t mode = stat(target_.c_str(), &st) == 0 ? (st.st_mode & 07777) : NewFileMode();
  (void)fchmod(fd, mode);
  close(fd);
}

AtomicOutputFile::~AtomicOutputFile() {
  if (!temp_.empty()) unlink(temp_.c_str());
}

void AtomicOutputFile::Commit() {
  if (temp_.empty()) return;
  // on disk before it takes the name: a crash after the rename never leaves an empty file
  const int fd = open(temp_.c_str(), O_RDONLY | O_CLOEXEC);
  const bool synced = fd >= 0 && fsync(fd) == 0;
  const int sync_errno = errno;
  if (fd >= 0) close(fd);
  if (!synced) {
    unlink(temp_.c_str());
    temp_.clear();
    throw std::runtime_error("cannot write " + target_ + ": " + std::strerror(sync_errno));
  }
  if (rename(temp_.c_str(), target_.c_str()) != 0) {
    const int e = errno;
    unlink(temp_.c_str());
    temp_.clear();
    throw std::runtime_error("cannot rename the output into place as " + target_ + ": " +
                             std::strerror(e));
  }
  temp_.clear();
}

}  // namespace armenv
