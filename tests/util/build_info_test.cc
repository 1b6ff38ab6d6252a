#include "asyncrl/util/build_info.h"

#include <gtest/gtest.h>

#include <string>

namespace asyncrl {
namespace {

TEST(BuildInfo, ThisBuildNamesTheCodeCompilerFlagsAndMachine) {
  const Provenance& p = ThisBuild();
  EXPECT_FALSE(p.version.empty());
  const bool hex = p.git_commit.size() == 40 && p.git_commit.find_first_not_of("0123456789abcdef") == std::string::npos;
  EXPECT_TRUE(hex || p.git_commit == "unknown") << p.git_commit;
  EXPECT_NE(p.compiler.find_first_of("0123456789"), std::string::npos) << p.compiler;  // id and version
  // the flags our targets really compile with (CMakeLists.txt's asyncrl_flags)
  EXPECT_NE(p.compiler_flags.find("-std=c++20"), std::string::npos) << p.compiler_flags;
  EXPECT_NE(p.compiler_flags.find("-fno-math-errno"), std::string::npos) << p.compiler_flags;
#if defined(__x86_64__) && defined(__AVX2__)
  // -march=native on this build machine (ASYNCRL_NATIVE) enables AVX2; the flag must say so
  EXPECT_NE(p.compiler_flags.find("-march=native"), std::string::npos) << p.compiler_flags;
#endif
  EXPECT_FALSE(p.cpu_model.empty());
  EXPECT_GE(p.nproc, 1);
  EXPECT_EQ(&ThisBuild(), &p);  // computed once
}

TEST(BuildInfo, TheChangeLineNamesWhatDiffersAndIsEmptyForTheSameBuild) {
  Provenance a;
  a.version = "0.1.0";
  a.git_commit = "1111111111111111111111111111111111111111";
  a.compiler = "GNU 12.2.0";
  a.compiler_flags = "-O3 -march=native";
  a.cpu_model = "Intel A";
  a.nproc = 16;
  Provenance b = a;
  b.nproc = 2;  // cores do not change what a thread computes
  EXPECT_EQ(DescribeProvenanceChange(a, b), "");
  b.git_commit = "2222222222222222222222222222222222222222";
  b.cpu_model = "AMD B";
  const std::string line = DescribeProvenanceChange(a, b);
  EXPECT_NE(line.find("commit 111111111111 -> 222222222222"), std::string::npos) << line;
  EXPECT_NE(line.find("CPU 'Intel A' -> 'AMD B'"), std::string::npos) << line;
  EXPECT_EQ(line.find('\n'), std::string::npos);
  b = a;
  b.compiler_flags = "-O3";
  EXPECT_NE(DescribeProvenanceChange(a, b).find("flags"), std::string::npos);
  b = a;
  b.git_dirty = true;
  EXPECT_NE(DescribeProvenanceChange(a, b).find("(dirty)"), std::string::npos);
  EXPECT_NE(DescribeProvenanceChange(b, b), "");  // uncommitted changes: nothing says they match
  EXPECT_NE(DescribeProvenanceChange(Provenance{}, a).find("does not record"), std::string::npos);
}

}  // namespace
}  // namespace asyncrl
