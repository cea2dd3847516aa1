// Atomic output files (base/io/output_file.h): the target changes only on Commit, all at once;
// a writer that fails (no Commit) leaves the old file as it was and no temporary behind; a
// device or a FIFO is refused, never renamed over.
#include "base/io/output_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace armenv {
namespace {

namespace fs = std::filesystem;

class OutputFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(ARMENV_BINARY_DIR) / "tests" /
           ("output_file_test_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  // => the names in the folder
  int Entries() const {
    int n = 0;
    for (const auto& e : fs::directory_iterator(dir_)) n += e.exists() ? 1 : 0;
    return n;
  }
  fs::path dir_;
};

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void Write(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
}

TEST_F(OutputFileTest, TheTargetChangesOnlyOnCommit) {
  const std::string target = Path("out.h5");
  Write(target, "old");
  ASSERT_EQ(chmod(target.c_str(), 0640), 0);
  {
    AtomicOutputFile out(target);
    EXPECT_NE(out.temp(), target);
    EXPECT_EQ(fs::path(out.temp()).parent_path(), fs::path(target).parent_path());
    Write(out.temp(), "new");
    EXPECT_EQ(Read(target), "old") << "replaced before Commit";
    out.Commit();
  }
  EXPECT_EQ(Read(target), "new");
  EXPECT_EQ(fs::status(target).permissions(), fs::perms(0640)) << "the old file's mode kept";
  EXPECT_EQ(Entries(), 1) << "a temporary was left behind";
}

TEST_F(OutputFileTest, AFailedWriterLeavesTheOldFileAndNoTemporary) {
  const std::string target = Path("out.h5");
  Write(target, "old");
  try {
    AtomicOutputFile out(target);
    Write(out.temp(), "partial");
    throw std::runtime_error("the writer failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(Read(target), "old");
  EXPECT_EQ(Entries(), 1);
  // a target that did not exist stays absent
  { AtomicOutputFile out(Path("new.h5")); }
  EXPECT_FALSE(fs::exists(Path("new.h5")));
  EXPECT_EQ(Entries(), 1);
}

TEST_F(OutputFileTest, ASymlinkIsKeptAndItsFileReplaced) {
  const std::string real = Path("real.h5"), link = Path("link.h5");
  Write(real, "old");
  fs::create_symlink(real, link);
  {
    AtomicOutputFile out(link);
    Write(out.temp(), "new");
    out.Commit();
  }
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(Read(real), "new");
}

TEST_F(OutputFileTest, DevicesFifosAndDirectoriesAreRefusedNeverReplaced) {
  const std::string fifo = Path("out.fifo");
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(CheckReplaceableOutput(fifo), "is a FIFO, not a regular file");
  EXPECT_THROW(AtomicOutputFile{fifo}, std::invalid_argument);
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_EQ(CheckReplaceableOutput("/dev/null"), "is a character device, not a regular file");
  EXPECT_THROW(AtomicOutputFile{"/dev/null"}, std::invalid_argument);
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
  EXPECT_EQ(CheckReplaceableOutput(dir_.string()), "is a directory, not a regular file");
  EXPECT_EQ(CheckReplaceableOutput(Path("absent.h5")), "");
  EXPECT_EQ(Entries(), 1);
  // a folder that cannot take a file: one error naming the target
  try {
    AtomicOutputFile out(Path("no/such/dir/out.h5"));
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no/such/dir/out.h5"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace armenv
