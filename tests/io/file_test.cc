#include "asyncrl/io/file.h"

#include <gtest/gtest.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>

#include "asyncrl/util/error.h"
#include "io/io_test_util.h"

namespace asyncrl::io {
namespace {

namespace fs = std::filesystem;
using testing::InChild;
using testing::Names;
using testing::ScratchDir;
using testing::Slurp;
using testing::WriteError;

// the IoError a call throws, or a failure
template <typename F>
IoError ErrorOf(F&& f) {
  try {
    f();
  } catch (const IoError& e) {
    return e;
  }
  ADD_FAILURE() << "expected an IoError";
  return IoError("", "", 0);
}

TEST(FaultSpec, ParsesTheGrammar) {
  const auto rules = fault::Parse("ckpt-*.bin:ENOSPC,metrics.csv:EIO:after=3,*:EFBIG:after=100:op=rename,x:28:op=sync");
  ASSERT_EQ(rules.size(), 4u);
  EXPECT_EQ(rules[0].path_glob, "ckpt-*.bin");
  EXPECT_EQ(rules[0].error, ENOSPC);
  EXPECT_EQ(rules[0].after, 0);
  EXPECT_EQ(rules[0].op, fault::Op::kWrite);
  EXPECT_EQ(rules[1].path_glob, "metrics.csv");
  EXPECT_EQ(rules[1].error, EIO);
  EXPECT_EQ(rules[1].after, 3);
  EXPECT_EQ(rules[2].error, EFBIG);
  EXPECT_EQ(rules[2].after, 100);
  EXPECT_EQ(rules[2].op, fault::Op::kRename);
  EXPECT_EQ(rules[3].error, 28);
  EXPECT_EQ(rules[3].op, fault::Op::kSync);
}

TEST(FaultSpec, BadSpecsAreInputErrorsNamingThePart) {
  for (const auto& [spec, expected] :
       std::vector<std::pair<std::string, std::string>>{{"ckpt-*.bin", "no GLOB:ERRNO"},
                                                        {":ENOSPC", "no GLOB:ERRNO"},
                                                        {"x:ENOSPACE", "unknown errno 'ENOSPACE'"},
                                                        {"x:0", "unknown errno '0'"},
                                                        {"x:EIO:after=-1", "after= takes a count"},
                                                        {"x:EIO:after=", "after= takes a count"},
                                                        {"x:EIO:op=truncate", "unknown op 'truncate'"},
                                                        {"x:EIO:every=2", "unknown field 'every=2'"},
                                                        {"a:EIO,", "rule ''"}}) {
    try {
      fault::Parse(spec);
      ADD_FAILURE() << spec << ": no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("ASYNCRL_FAULT"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << spec << ": " << e.what();
    }
  }
}

TEST(FaultSpec, TheEnvironmentVariableIsReadAndCanBeBad) {
  const fs::path dir = ScratchDir("env");
  const std::string path = (dir / "summary.json").string();
  ::setenv("ASYNCRL_FAULT", "summary.json:EDQUOT", 1);
  fault::ReloadFromEnvironment();
  const IoError e = ErrorOf([&] { WriteFileAtomic(path, "x"); });
  EXPECT_EQ(e.error_number(), EDQUOT);
  ::setenv("ASYNCRL_FAULT", "summary.json:NOPE", 1);
  EXPECT_THROW(fault::ReloadFromEnvironment(), InputError);
  ::unsetenv("ASYNCRL_FAULT");
  fault::ReloadFromEnvironment();
  WriteFileAtomic(path, "fine");
  EXPECT_EQ(Slurp(path), "fine");
  fault::Clear();
  fs::remove_all(dir);
}

struct AtomicCase {
  int error;
  fault::Op op;
};

class AtomicWriteFault : public ::testing::TestWithParam<AtomicCase> {};

// Every stage of an atomic write, failed with every errno that matters: one IoError
// naming the file (not its temporary) and the OS's text; the old content intact and no
// temporary left.
TEST_P(AtomicWriteFault, NamesTheFileKeepsTheOldContentLeavesNoTemporary) {
  const fs::path dir = ScratchDir("atomic");
  const std::string path = (dir / "summary.json").string();
  WriteFileAtomic(path, "old content");
  {
    fault::Scoped faults({.path_glob = "summary.json", .error = GetParam().error, .op = GetParam().op});
    const IoError e = ErrorOf([&] { WriteFileAtomic(path, "new content, longer than the old"); });
    EXPECT_EQ(std::string(e.what()), WriteError(path, GetParam().error));
    EXPECT_EQ(e.path(), path);
    EXPECT_EQ(e.error_number(), GetParam().error);
  }
  EXPECT_EQ(Slurp(path), "old content");
  EXPECT_EQ(Names(dir), std::vector<std::string>{"summary.json"});
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(EveryStage, AtomicWriteFault,
                         ::testing::Values(AtomicCase{ENOSPC, fault::Op::kWrite}, AtomicCase{EIO, fault::Op::kWrite},
                                           AtomicCase{EFBIG, fault::Op::kWrite}, AtomicCase{ENOSPC, fault::Op::kOpen},
                                           AtomicCase{EIO, fault::Op::kSync}, AtomicCase{EIO, fault::Op::kClose},
                                           AtomicCase{EACCES, fault::Op::kRename}),
                         [](const auto& info) {
                           return testing::OpName(info.param.op) + "_" + std::to_string(info.param.error);
                         });

TEST(AtomicWrite, AfterCountsTheWritesOfMatchingFilesOnly) {
  const fs::path dir = ScratchDir("after");
  const std::string a = (dir / "a.json").string(), b = (dir / "b.json").string();
  const fault::Scoped faults({.path_glob = "a.*", .error = ENOSPC, .after = 2});
  WriteFileAtomic(a, "1");
  WriteFileAtomic(b, "b1");  // another file: not counted, never failed
  WriteFileAtomic(a, "2");
  EXPECT_EQ(ErrorOf([&] { WriteFileAtomic(a, "3"); }).error_number(), ENOSPC);  // the 3rd write
  EXPECT_EQ(ErrorOf([&] { WriteFileAtomic(a, "4"); }).error_number(), ENOSPC);  // and every later one
  WriteFileAtomic(b, "b2");
  EXPECT_EQ(Slurp(a), "2");
  EXPECT_EQ(Slurp(b), "b2");
  fs::remove_all(dir);
}

TEST(AtomicWrite, AStarRuleCountsEveryFileAndMatchesTheFinalNameOnly) {
  const fs::path dir = ScratchDir("star");
  {
    const fault::Scoped faults({.path_glob = "*", .error = EFBIG, .after = 3});
    for (int i = 0; i < 3; ++i) WriteFileAtomic((dir / ("f" + std::to_string(i))).string(), "x");
    EXPECT_EQ(ErrorOf([&] { WriteFileAtomic((dir / "g").string(), "x"); }).path(), (dir / "g").string());
  }
  {
    // the temporary's name is never matched: a rule for it does nothing
    const fault::Scoped faults({.path_glob = ".*.tmp", .error = EIO});
    WriteFileAtomic((dir / "h").string(), "x");
  }
  EXPECT_EQ(Names(dir), (std::vector<std::string>{"f0", "f1", "f2", "h"}));
  fs::remove_all(dir);
}

TEST(AtomicWrite, ARealFileSizeLimitIsEfbigAndLeavesTheOldFile) {
  const fs::path dir = ScratchDir("fsize");
  const std::string path = (dir / "ckpt-1.bin").string();
  WriteFileAtomic(path, "small");
  const std::string failure = InChild({.file_size = 4096}, [&]() -> std::string {
    try {
      WriteFileAtomic(path, std::string(100000, 'x'));
    } catch (const IoError& e) {
      return std::string(e.what()) == WriteError(path, EFBIG) ? "" : std::string("wrong message: ") + e.what();
    }
    return "no IoError";
  });
  EXPECT_EQ(failure, "");
  EXPECT_EQ(Slurp(path), "small");
  EXPECT_EQ(Names(dir), std::vector<std::string>{"ckpt-1.bin"});
  fs::remove_all(dir);
}

TEST(OutFile, EveryStageFailsWithAnIoErrorNamingTheFile) {
  const fs::path dir = ScratchDir("out");
  const std::string path = (dir / "episodes.csv").string();
  {
    const fault::Scoped faults({.path_glob = "episodes.csv", .error = EACCES, .op = fault::Op::kOpen});
    EXPECT_EQ(std::string(ErrorOf([&] { OutFile f(path, OutFile::Mode::kCreate); }).what()), WriteError(path, EACCES));
  }
  OutFile f(path, OutFile::Mode::kCreate);
  f.Write("a\n");
  {
    const fault::Scoped faults({.path_glob = "episodes.csv", .error = ENOSPC, .after = 1});
    f.Write("b\n");
    EXPECT_EQ(std::string(ErrorOf([&] { f.Write("c\n"); }).what()), WriteError(path, ENOSPC));
  }
  {
    const fault::Scoped faults({.path_glob = "episodes.csv", .error = EIO, .op = fault::Op::kSync});
    EXPECT_EQ(ErrorOf([&] { f.Sync(); }).error_number(), EIO);
  }
  {
    const fault::Scoped faults({.path_glob = "episodes.csv", .error = EIO, .op = fault::Op::kClose});
    EXPECT_EQ(ErrorOf([&] { f.Close(); }).error_number(), EIO);
  }
  EXPECT_FALSE(f.is_open());
  EXPECT_EQ(Slurp(path), "a\nb\n");
  OutFile g(path, OutFile::Mode::kAppend);
  g.Write("d\n");
  g.Close();
  EXPECT_EQ(Slurp(path), "a\nb\nd\n");
  fs::remove_all(dir);
}

TEST(CommitFile, MovesTheTemporaryOrRemovesItOnFailure) {
  const fs::path dir = ScratchDir("commit");
  const std::string temp = (dir / ".clip.partial.mp4").string(), path = (dir / "clip.mp4").string();
  std::ofstream(temp) << "frames";
  {
    const fault::Scoped faults({.path_glob = "clip.mp4", .error = ENOSPC});
    EXPECT_EQ(std::string(ErrorOf([&] { CommitFile(temp, path); }).what()), WriteError(path, ENOSPC));
  }
  EXPECT_TRUE(Names(dir).empty());
  std::ofstream(temp) << "frames";
  {
    const fault::Scoped faults({.path_glob = "clip.mp4", .error = EIO, .op = fault::Op::kRename});
    EXPECT_EQ(ErrorOf([&] { CommitFile(temp, path); }).error_number(), EIO);
  }
  EXPECT_TRUE(Names(dir).empty());
  std::ofstream(temp) << "frames";
  CommitFile(temp, path);
  EXPECT_EQ(Names(dir), std::vector<std::string>{"clip.mp4"});
  EXPECT_EQ(Slurp(path), "frames");
  // a temporary that is not there is an IoError too (naming the target)
  EXPECT_EQ(ErrorOf([&] { CommitFile(temp, path); }).path(), path);
  fs::remove_all(dir);
}

TEST(ProbeWritableDir, SaysWhyAndLeavesNothing) {
  const fs::path dir = ScratchDir("probe");
  EXPECT_EQ(ProbeWritableDir(dir.string()), 0);
  EXPECT_TRUE(Names(dir).empty());
  EXPECT_EQ(ProbeWritableDir((dir / "missing").string()), ENOENT);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace asyncrl::io
