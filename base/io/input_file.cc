#include "base/io/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace armenv {

namespace {

// (stat mode) => what kind of file it is, in words
const char* KindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "a special file";
}

std::string TooLarge(uint64_t size, uint64_t limit) {
  std::string text =
      "is " + std::to_string(size) + " bytes, over the " + std::to_string(limit) + "-byte";
  if (limit % (uint64_t{1} << 20) == 0) text += " (" + std::to_string(limit >> 20) + " MiB)";
  return text + " input limit";
}

// (stat of an open file, limit) => "" or the reason it is refused
std::string CheckStat(const struct stat& st, uint64_t limit) {
  if (!S_ISREG(st.st_mode)) return std::string("is ") + KindOf(st.st_mode) + ", not a regular file";
  if (static_cast<uint64_t>(st.st_size) > limit) {
    return TooLarge(static_cast<uint64_t>(st.st_size), limit);
  }
  return "";
}

// a file descriptor closed on scope exit
struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) close(fd);
  }
};

// (path) => opened without blocking (a FIFO with no writer would block a plain open)
std::string Open(const std::string& path, Fd* file) {
  file->fd = open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (file->fd < 0) return std::string("cannot open it: ") + std::strerror(errno);
  return "";
}

}  // namespace

std::string CheckInputFile(const std::string& path, uint64_t limit) {
  // stat after opening, so the answer is about the file the name points to now
  Fd file;
  if (std::string e = Open(path, &file); !e.empty()) return e;
  struct stat st {};
  if (fstat(file.fd, &st) != 0) return std::string("cannot stat it: ") + std::strerror(errno);
  return CheckStat(st, limit);
}

std::string ReadInputFile(const std::string& path, std::string* bytes, uint64_t limit) {
  bytes->clear();
  Fd file;
  if (std::string e = Open(path, &file); !e.empty()) return e;
  struct stat st {};
  if (fstat(file.fd, &st) != 0) return std::string("cannot stat it: ") + std::strerror(errno);
  if (std::string e = CheckStat(st, limit); !e.empty()) return e;
  // read at most limit + 1 bytes: a file that grew past the limit is refused, never slurped
  bytes->reserve(static_cast<size_t>(st.st_size));
  char buffer[1 << 16];
  uint64_t total = 0;
  for (;;) {
    const ssize_t n = read(file.fd, buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      bytes->clear();
      return std::string("cannot read it: ") + std::strerror(errno);
    }
    if (n == 0) break;
    total += static_cast<uint64_t>(n);
    if (total > limit) {
      bytes->clear();
      return TooLarge(total, limit) + " (it grew while being read)";
    }
    bytes->append(buffer, static_cast<size_t>(n));
  }
  return "";
}

}  // namespace armenv
