// Durable saves: the target changes only at commit; an interrupted save (no commit: a crash between
// write and rename) leaves the old file intact and no temporary behind; errors name the file; appended
// lines accumulate.
#include "pointact/core/durable_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <thread>

#include "pointact/core/file_io.h"

namespace pointact::core {
namespace {

namespace fs = std::filesystem;

class DurableFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pointact_durable_" + std::to_string(getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const char* name) const { return (dir_ / name).string(); }
  int entries() const {
    return static_cast<int>(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }
  static std::string read(const std::string& p) {
    std::string s;
    EXPECT_TRUE(read_file(p, &s).is_ok());
    return s;
  }
  fs::path dir_;
};

TEST_F(DurableFileTest, ReplacesTheFileAndLeavesNoTemporary) {
  ASSERT_TRUE(write_file_durably(path("calibration.yaml"), "old\n").is_ok());
  ASSERT_TRUE(write_file_durably(path("calibration.yaml"), "new\n").is_ok());
  EXPECT_EQ(read(path("calibration.yaml")), "new\n");
  EXPECT_EQ(entries(), 1);
}

TEST_F(DurableFileTest, AnInterruptedSaveLeavesTheOldFileIntact) {
  ASSERT_TRUE(write_file_durably(path("model.safetensors"), "the old model").is_ok());
  {
    DurableFile f;
    ASSERT_TRUE(f.open(path("model.safetensors")).is_ok());
    ASSERT_TRUE(f.write("half of a new", 13).is_ok());
    EXPECT_TRUE(fs::exists(f.temp_path()));
    EXPECT_EQ(read(path("model.safetensors")), "the old model");  // written, not yet renamed
  }  // destroyed between write and rename: what a crash there leaves, minus the temporary
  EXPECT_EQ(read(path("model.safetensors")), "the old model");
  EXPECT_EQ(entries(), 1);
}

TEST_F(DurableFileTest, CommitMakesTheNewContentVisibleAtOnce) {
  ASSERT_TRUE(write_file_durably(path("report.json"), "{}").is_ok());
  DurableFile f;
  ASSERT_TRUE(f.open(path("report.json")).is_ok());
  ASSERT_TRUE(f.write("{\"a\":", 5).is_ok());
  ASSERT_TRUE(f.write("1}", 2).is_ok());
  ASSERT_TRUE(f.commit().is_ok());
  EXPECT_EQ(read(path("report.json")), "{\"a\":1}");
  EXPECT_EQ(entries(), 1);
}

TEST_F(DurableFileTest, AMissingFolderIsAnErrorNamingTheFile) {
  const std::string p = path("no/such/folder/calibration.yaml");
  const Status st = write_file_durably(p, "x");
  ASSERT_FALSE(st.is_ok());
  EXPECT_NE(std::string(st.message()).find(p), std::string::npos) << st.message();
}

TEST_F(DurableFileTest, ANewFileHasTheUsualModeNotMkstemps0600) {
  const mode_t old_mask = ::umask(022);  // 0600 would pass by chance under umask 077
  ASSERT_TRUE(write_file_durably(path("a.yaml"), "x").is_ok());
  ::umask(old_mask);
  EXPECT_EQ(static_cast<mode_t>(fs::status(path("a.yaml")).permissions()) & 0777, 0644u);
}

TEST_F(DurableFileTest, AReplacedFileKeepsItsMode) {
  ASSERT_TRUE(write_file_durably(path("key.pem"), "old").is_ok());
  fs::permissions(path("key.pem"), fs::perms::owner_read | fs::perms::owner_write);
  ASSERT_TRUE(write_file_durably(path("key.pem"), "new").is_ok());
  EXPECT_EQ(read(path("key.pem")), "new");
  EXPECT_EQ(static_cast<mode_t>(fs::status(path("key.pem")).permissions()) & 0777, 0600u);
}

TEST_F(DurableFileTest, ASymlinkIsFollowedAndKept) {
  ASSERT_TRUE(write_file_durably(path("real.yaml"), "old").is_ok());
  fs::create_symlink("real.yaml", dir_ / "link.yaml");
  ASSERT_TRUE(write_file_durably(path("link.yaml"), "new").is_ok());
  EXPECT_TRUE(fs::is_symlink(dir_ / "link.yaml"));
  EXPECT_EQ(read(path("real.yaml")), "new");
  EXPECT_EQ(entries(), 2);
}

TEST_F(DurableFileTest, AFolderInTheWayIsAnErrorAndLeavesNoTemporary) {
  fs::create_directories(dir_ / "calibration.yaml");
  const Status st = write_file_durably(path("calibration.yaml"), "x");
  ASSERT_FALSE(st.is_ok());
  EXPECT_NE(std::string(st.message()).find("calibration.yaml"), std::string::npos) << st.message();
  EXPECT_EQ(entries(), 1);  // the folder, and no temporary
}

TEST_F(DurableFileTest, AFifoIsWrittenAsAStreamNotReplaced) {
  // Like --stats-json /dev/stdout or a pipe: nothing to replace, so the bytes go through it.
  ASSERT_EQ(::mkfifo(path("stats.fifo").c_str(), 0600), 0);
  std::string got;
  std::thread reader([&] { EXPECT_TRUE(read_file(path("stats.fifo"), &got).is_ok()); });
  EXPECT_TRUE(write_file_durably(path("stats.fifo"), "stats").is_ok());
  reader.join();
  EXPECT_EQ(got, "stats");
  EXPECT_TRUE(fs::is_fifo(dir_ / "stats.fifo"));
  EXPECT_EQ(entries(), 1);
}

TEST_F(DurableFileTest, AppendedLinesAccumulate) {
  ASSERT_TRUE(append_line_durably(path("poses.csv"), "image,x_m").is_ok());
  ASSERT_TRUE(append_line_durably(path("poses.csv"), "a.png,1").is_ok());
  ASSERT_TRUE(append_line_durably(path("poses.csv"), "b.png,2").is_ok());
  EXPECT_EQ(read(path("poses.csv")), "image,x_m\na.png,1\nb.png,2\n");
  EXPECT_FALSE(append_line_durably(path("no/poses.csv"), "x").is_ok());
}

TEST_F(DurableFileTest, WriteTextFileIsDurable) {
  ASSERT_TRUE(write_text_file(path("stats.json"), "1").is_ok());
  ASSERT_TRUE(write_text_file(path("stats.json"), "2").is_ok());
  EXPECT_EQ(read(path("stats.json")), "2");
  EXPECT_EQ(entries(), 1);
}

}  // namespace
}  // namespace pointact::core
