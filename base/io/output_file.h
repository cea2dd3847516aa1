// Writing output files so that a failure loses nothing: the output goes into a temporary file
// beside the target and is renamed over it only once complete, so a run that fails leaves the
// old file as it was and no partial one. Only regular files (or names not taken yet) are
// replaced this way; a device, a FIFO or a socket is never renamed over (docs/input_limits.md
// "Output files"): writers that cannot stream into one in place refuse it (CheckReplaceableOutput).
#pragma once

#include <string>

namespace armenv {

// (path) => "" when `path` is a regular file (symlinks followed) or does not exist yet, else the
// reason, without the path: "is a character device, not a regular file", "is a directory, not
// a regular file"
[[nodiscard]] std::string CheckReplaceableOutput(const std::string& path);

class AtomicOutputFile {
 public:
  // (target) => an empty temporary file created beside it (same directory, so the rename stays
  // on one file system), with the old file's permission bits or 0666 minus the umask. A
  // symlinked target is replaced where it points. Throws std::invalid_argument naming the target
  // when it exists and is not a regular file, std::runtime_error when the temporary cannot be
  // made.
  explicit AtomicOutputFile(const std::string& target);
  // removes the temporary unless Commit succeeded
  ~AtomicOutputFile();
  AtomicOutputFile(const AtomicOutputFile&) = delete;
  AtomicOutputFile& operator=(const AtomicOutputFile&) = delete;

  const std::string& target() const { return target_; }
  const std::string& temp() const { return temp_; }
  // => the temporary synced to disk and renamed over the target. Throws std::runtime_error
  // naming the target (the temporary is then removed, the target untouched).
  void Commit();

 private:
  std::string target_;  // the file replaced (a symlink resolved)
  std::string temp_;    // "" once committed
};

}  // namespace armenv
