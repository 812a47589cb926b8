#include <furrow/core/atomic_file.h>
#include <furrow/core/error.h>

#include "support/expect.h"
#include "support/test_data.h"

#include <gtest/gtest.h>

namespace furrow {
namespace {

TEST(AtomicFile, WritesAndLeavesNoTemporary) {
  test::TempDir tmp;
  write_file_atomically(tmp / "a.txt", Overwrite::forbid, [](std::ostream& o) { o << "hello"; });
  EXPECT_EQ(test::read_text(tmp / "a.txt"), "hello");
  EXPECT_EQ(tmp.entries(), std::vector<std::string>{"a.txt"});
}

TEST(AtomicFile, RefusesToOverwriteWithoutPermission) {
  test::TempDir tmp;
  test::write_text(tmp / "a.txt", "old");
  EXPECT_THROW(write_file_atomically(tmp / "a.txt", Overwrite::forbid, [](std::ostream& o) { o << "new"; }), IoError);
  EXPECT_EQ(test::read_text(tmp / "a.txt"), "old");
  write_file_atomically(tmp / "a.txt", Overwrite::allow, [](std::ostream& o) { o << "new"; });
  EXPECT_EQ(test::read_text(tmp / "a.txt"), "new");
}

TEST(AtomicFile, FailedWriterLeavesNothing) {
  test::TempDir tmp;
  EXPECT_THROW(write_file_atomically(tmp / "a.txt", Overwrite::forbid,
                                     [](std::ostream& o) {
                                       o << "partial";
                                       throw InvalidInput("boom");
                                     }),
               InvalidInput);
  EXPECT_TRUE(tmp.entries().empty());
}

TEST(AtomicFile, FailedWriterKeepsTheOldFile) {
  test::TempDir tmp;
  test::write_text(tmp / "a.txt", "old");
  EXPECT_THROW(write_file_atomically(tmp / "a.txt", Overwrite::allow,
                                     [](std::ostream&) { throw InvalidInput("boom"); }),
               InvalidInput);
  EXPECT_EQ(test::read_text(tmp / "a.txt"), "old");
  EXPECT_EQ(tmp.entries(), std::vector<std::string>{"a.txt"});
}

TEST(AtomicFile, MissingFolderAndDirectoryTarget) {
  test::TempDir tmp;
  EXPECT_THROW(check_output_path(tmp / "no" / "a.txt", Overwrite::allow), IoError);
  EXPECT_THROW(check_output_path(tmp.path(), Overwrite::allow), IoError);
}

TEST(AtomicFile, FileSizeLimitIsAnIoError) {
  // A write that hits the disk's end (here: a 1-byte stream failure simulated by a bad stream state).
  test::TempDir tmp;
  EXPECT_THROW(write_file_atomically(tmp / "a.txt", Overwrite::forbid,
                                     [](std::ostream& o) { o.setstate(std::ios::badbit); }),
               IoError);
  EXPECT_TRUE(tmp.entries().empty());
}

// Durability (fsync of the file, then of its folder) cannot be shown without cutting the power; what
// can be checked is that the syncs run on the right paths and that a path they cannot open is an
// IoError naming it, the temporary file removed.
TEST(AtomicFile, SyncsNameWhatTheyCannotFlush) {
  test::TempDir tmp;
  test::write_text(tmp / "a.txt", "x");
  sync_file(tmp / "a.txt");
  sync_directory(tmp.path());
  test::expect_io_error([&] { sync_file(tmp / "missing.txt"); }, "missing.txt");
  test::expect_io_error([&] { sync_directory(tmp / "a.txt"); }, "a.txt");
  test::expect_io_error([&] { commit_temporary(tmp / "gone.tmp", tmp / "b.txt"); }, "gone.tmp");
  EXPECT_EQ(tmp.entries(), std::vector<std::string>{"a.txt"});
}

}  // namespace
}  // namespace furrow
