#include "asyncrl/runtime/console.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace asyncrl::runtime {
namespace {

StatusLine::Figures Some() {
  StatusLine::Figures f;
  f.wall_s = 10;
  f.global_steps = 1000000;
  f.steps_per_s = 100000;
  f.mean100 = NAN;
  f.target = NAN;
  return f;
}

// The status line warns when the process got much less CPU than its threads could use,
// min(threads, usable cores); not when it got about all of it, nor when it was not measured.
TEST(StatusLine, WarnsWhenTheProcessGetsMuchLessCpuThanItsThreadsCouldUse) {
  StatusLine::Figures f = Some();
  EXPECT_EQ(StatusLine::Render(f).find("! CPU"), std::string::npos);  // not measured
  f.cpu_of_usable = 0.97;
  f.could_use_cores = 2;
  f.other_load = 0.01;
  EXPECT_EQ(StatusLine::Render(f).find("! CPU"), std::string::npos) << StatusLine::Render(f);
  f.cpu_of_usable = 0.42;
  f.other_load = 0.55;
  const std::string line = StatusLine::Render(f);
  EXPECT_NE(line.find("  ! CPU 42% of 2 cores (other processes 55%)"), std::string::npos) << line;
  f.could_use_cores = 1;
  f.other_load = NAN;
  EXPECT_NE(StatusLine::Render(f).find("! CPU 42% of 1 core"), std::string::npos) << StatusLine::Render(f);
  EXPECT_EQ(StatusLine::Render(f).find("other processes"), std::string::npos);
}

}  // namespace
}  // namespace asyncrl::runtime
