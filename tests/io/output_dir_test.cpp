// Output folders (io/output_dir.h): a committed folder lists what furrow wrote; --force replaces only
// furrow's folders and only its files; protected folders are refused; a failed swap keeps the old one.
#include "support/test_data.h"

#include <furrow/core/error.h>
#include <furrow/io/output_dir.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

namespace furrow {
namespace {
namespace fs = std::filesystem;

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

// A furrow output with `files` (each holding its own name plus `tag`), committed through the class.
void make_output(const fs::path& dir, const std::vector<std::string>& files, const std::string& tag,
                 Overwrite overwrite = Overwrite::forbid) {
  StagedOutputDir s(dir, overwrite);
  for (const std::string& f : files) write(s.path() / f, f + tag);
  s.commit();
}

template <class F>
std::string io_error(F&& f) {
  try {
    f();
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}

TEST(OutputDir, ACommittedFolderListsTheFilesFurrowWrote) {
  test::TempDir tmp;
  const fs::path out = tmp / "out";
  make_output(out, {"a.txt", "sub/b.txt"}, "1");
  EXPECT_EQ(output_dir_files(out), (std::vector<std::string>{"a.txt", "sub/b.txt"}));
  EXPECT_TRUE(fs::exists(out / kOutputMarker));
  EXPECT_EQ(tmp.entries(), (std::vector<std::string>{"out"})) << "no temporary folder left";
  // without --force an existing output is refused
  EXPECT_NE(io_error([&] { StagedOutputDir(out, Overwrite::forbid); }).find("already exists; pass --force"),
            std::string::npos);
  // an uncommitted folder vanishes and leaves the old output alone
  { StagedOutputDir s(out, Overwrite::allow); write(s.path() / "c.txt", "x"); }
  EXPECT_EQ(tmp.entries(), (std::vector<std::string>{"out"}));
  EXPECT_EQ(test::read_text(out / "a.txt"), "a.txt1");
}

TEST(OutputDir, ForceReplacesFurrowsFolderAndOnlyItsFiles) {
  test::TempDir tmp;
  const fs::path out = tmp / "out";
  make_output(out, {"a.txt", "sub/b.txt"}, "1");
  make_output(out, {"c.txt"}, "2", Overwrite::allow);
  EXPECT_EQ(test::read_text(out / "c.txt"), "c.txt2");
  EXPECT_FALSE(fs::exists(out / "a.txt"));
  EXPECT_FALSE(fs::exists(out / "sub"));
  EXPECT_EQ(tmp.entries(), (std::vector<std::string>{"out"})) << "the old folder is gone, not kept aside";

  // a user's file inside: refused before anything is written, and the message names it
  write(out / "notes.txt", "mine");
  const std::string e = io_error([&] { StagedOutputDir(out, Overwrite::allow); });
  EXPECT_NE(e.find("1 file furrow did not write (notes.txt)"), std::string::npos) << e;
  EXPECT_EQ(test::read_text(out / "notes.txt"), "mine");
  EXPECT_EQ(test::read_text(out / "c.txt"), "c.txt2");
  EXPECT_EQ(tmp.entries(), (std::vector<std::string>{"out"}));

  // a folder furrow did not make is never replaced
  const fs::path theirs = tmp / "theirs";
  write(theirs / "x.txt", "theirs");
  const std::string e2 = io_error([&] { StagedOutputDir(theirs, Overwrite::allow); });
  EXPECT_NE(e2.find("was not made by furrow"), std::string::npos) << e2;
  EXPECT_EQ(test::read_text(theirs / "x.txt"), "theirs");
  EXPECT_TRUE(remove_output_dir(theirs / "missing")) << "nothing to remove";
  EXPECT_NE(io_error([&] { remove_output_dir(theirs); }).find("was not made by furrow"), std::string::npos);
  EXPECT_TRUE(fs::exists(theirs / "x.txt"));
  // a file is not a folder to replace
  write(tmp / "file", "f");
  EXPECT_NE(io_error([&] { StagedOutputDir(tmp / "file", Overwrite::allow); }).find("is not a folder"), std::string::npos);
}

TEST(OutputDir, AFileThatAppearsWhileTheCommandRunsIsKept) {
  test::TempDir tmp;
  const fs::path out = tmp / "out";
  make_output(out, {"a.txt"}, "1");
  StagedOutputDir s(out, Overwrite::allow);
  write(s.path() / "b.txt", "b");
  write(out / "late.txt", "mine");  // after the check, before the swap
  EXPECT_NE(io_error([&] { s.commit(); }).find("late.txt"), std::string::npos) << "checked again at the swap";
  EXPECT_EQ(test::read_text(out / "late.txt"), "mine");
  EXPECT_EQ(test::read_text(out / "a.txt"), "a.txt1");
}

TEST(OutputDir, AFailedSwapKeepsTheOldOutput) {
  test::TempDir tmp;
  const fs::path out = tmp / "out";
  make_output(out, {"a.txt", "sub/b.txt"}, "1");
  // the old output goes aside, then the new one cannot be renamed into place (it is not there)
  const std::string e = io_error([&] { swap_output_dir(tmp / "vanished", out, Overwrite::allow); });
  EXPECT_NE(e.find("the old output is unchanged"), std::string::npos) << e;
  EXPECT_EQ(test::read_text(out / "a.txt"), "a.txt1");
  EXPECT_EQ(test::read_text(out / "sub/b.txt"), "sub/b.txt1");
  EXPECT_EQ(output_dir_files(out), (std::vector<std::string>{"a.txt", "sub/b.txt"}));
  EXPECT_EQ(tmp.entries(), (std::vector<std::string>{"out"})) << "no aside folder left";
}

TEST(OutputDir, TheRootHomeAndWorkingFoldersAreRefused) {
  test::TempDir tmp;
  const fs::path out = tmp / "a" / "b";
  make_output(tmp / "a", {"x.txt"}, "1");
  const fs::path before = fs::current_path();
  fs::create_directories(out);
  fs::current_path(out);
  for (const fs::path& p : {fs::path("."), fs::path(".."), fs::path("../"), tmp / "a"}) {
    const std::string e = io_error([&] { check_output_dir(p, Overwrite::allow); });
    EXPECT_NE(e.find("working folder or a folder above it"), std::string::npos) << p << ": " << e;
  }
  fs::current_path(before);
  EXPECT_NE(io_error([&] { check_output_dir("/", Overwrite::allow); }).find("root"), std::string::npos);
  if (const char* home = std::getenv("HOME"); home && fs::is_directory(home) && !fs::equivalent(home, before)) {
    EXPECT_NE(io_error([&] { check_output_dir(home, Overwrite::allow); }).find("home folder"), std::string::npos);
  }
  EXPECT_TRUE(fs::exists(tmp / "a" / "x.txt"));
}

TEST(OutputDir, AMarkerNeverPointsOutsideItsFolder) {
  test::TempDir tmp;
  write(tmp / "victim.txt", "keep");
  write(tmp / "out" / kOutputMarker, R"({"furrow_output": 1, "files": ["../victim.txt"]})");
  EXPECT_NE(io_error([&] { output_dir_files(tmp / "out"); }).find("not a path inside the folder"), std::string::npos);
  fs::create_directories(tmp / "out2");
  EXPECT_TRUE(remove_files_and_empty_folders(tmp / "out2", {"../victim.txt", "/etc/hostname"})) << "empty, so gone";
  EXPECT_EQ(test::read_text(tmp / "victim.txt"), "keep");
}

}  // namespace
}  // namespace furrow
