// The one reader of input files (base/io/input_file.h): regular files within the limit are read
// whole; devices, FIFOs, directories, symlinks to devices and huge (sparse) files are refused
// at once with the reason, never read.
#include "base/io/input_file.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace armenv {
namespace {

namespace fs = std::filesystem;

// a fresh folder under the build tree, removed at the end
class InputFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(ARMENV_BINARY_DIR) / "tests" /
           ("input_file_test_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::string Write(const std::string& name, const std::string& bytes) const {
    std::ofstream(Path(name), std::ios::binary) << bytes;
    return Path(name);
  }
  fs::path dir_;
};

// (path) => the reason ReadInputFile refuses it ("" when it reads)
std::string Refusal(const std::string& path, uint64_t limit = kMaxInputFileBytes) {
  std::string bytes = "stale";
  const std::string reason = ReadInputFile(path, &bytes, limit);
  if (!reason.empty()) {
    EXPECT_EQ(bytes, "") << "nothing is returned with a refusal";
  }
  // the stat-only check agrees with the reader
  EXPECT_EQ(CheckInputFile(path, limit), reason) << path;
  return reason;
}

TEST_F(InputFileTest, ReadsARegularFileWholeAndAnEmptyOne) {
  const std::string text(200000, 'x');
  std::string bytes;
  EXPECT_EQ(ReadInputFile(Write("a.txt", text + "end"), &bytes), "");
  EXPECT_EQ(bytes, text + "end");
  EXPECT_EQ(ReadInputFile(Write("empty.txt", ""), &bytes), "");
  EXPECT_EQ(bytes, "");
}

TEST_F(InputFileTest, RefusesDevicesWithoutReadingThem) {
  // both would never end: /dev/zero and /dev/urandom are endless character devices
  for (const char* device : {"/dev/zero", "/dev/urandom"}) {
    EXPECT_EQ(Refusal(device), "is a character device, not a regular file") << device;
  }
  // a symlink is followed to what it names
  fs::create_symlink("/dev/zero", Path("zero_link"));
  EXPECT_EQ(Refusal(Path("zero_link")), "is a character device, not a regular file");
}

TEST_F(InputFileTest, RefusesAFifoWithoutBlockingAndADirectory) {
  // no writer: a plain open would block forever
  ASSERT_EQ(mkfifo(Path("fifo").c_str(), 0600), 0);
  EXPECT_EQ(Refusal(Path("fifo")), "is a FIFO, not a regular file");
  EXPECT_EQ(Refusal(dir_.string()), "is a directory, not a regular file");
}

TEST_F(InputFileTest, RefusesAFileOverTheLimitWithoutReadingIt) {
  // a 2 GB sparse file: allocating it whole would exhaust memory
  const std::string big = Path("sparse.bin");
  {
    const int fd = open(big.c_str(), O_CREAT | O_WRONLY, 0600);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(ftruncate(fd, off_t{2} << 30), 0);
    close(fd);
  }
  EXPECT_EQ(Refusal(big), "is 2147483648 bytes, over the 67108864-byte (64 MiB) input limit");
  // the limit is inclusive
  const std::string small = Write("ten.txt", "0123456789");
  EXPECT_EQ(Refusal(small, 10), "");
  EXPECT_EQ(Refusal(small, 9), "is 10 bytes, over the 9-byte input limit");
}

TEST_F(InputFileTest, NamesTheSystemErrorOfAMissingFile) {
  EXPECT_EQ(Refusal(Path("missing.yaml")), "cannot open it: No such file or directory");
}

}  // namespace
}  // namespace armenv
