// Reading input files safely: every file a command line names (URDF, spec YAML, controllers
// YAML, env config, trajectory CSV, MJCF, meshes) is read or checked through here, so a device,
// a FIFO, a directory or a huge file is refused with one reason instead of hanging the reader
// or exhausting memory. docs/input_limits.md documents the limit.
#pragma once

#include <cstdint>
#include <string>

namespace armenv {

// the largest input file armenv reads, bytes (64 MiB: the biggest mesh MuJoCo 2.2 loads, a
// 200000-face binary STL, is 10 MB; a 6-joint trajectory of one million rows is about 60 MB)
constexpr uint64_t kMaxInputFileBytes = uint64_t{64} << 20;

// (path, limit) => "" when `path` names a regular file (symlinks followed) of at most `limit`
// bytes, else the reason, without the path: "is a directory, not a regular file", "is a FIFO,
// not a regular file", "is 2147483648 bytes, over the 67108864-byte (64 MiB) input limit",
// "cannot open it: No such file or directory". For files another library opens by name
// (MuJoCo's XML reader, its mesh loader).
[[nodiscard]] std::string CheckInputFile(const std::string& path,
                                         uint64_t limit = kMaxInputFileBytes);

// (path, limit) => *bytes = the whole file and "" on success; else the reason as for
// CheckInputFile (also when the file grows past the limit while being read). Never blocks on a
// FIFO and never reads more than `limit` + 1 bytes.
[[nodiscard]] std::string ReadInputFile(const std::string& path, std::string* bytes,
                                        uint64_t limit = kMaxInputFileBytes);

}  // namespace armenv
