// The `asyncrl` command line (DESIGN.md, Contracts). Exit codes: 0 done, 2 bad input,
// 130 stopped by SIGINT/SIGTERM after writing what it had, 1 anything else.
#pragma once

namespace asyncrl::cli {

int Main(int argc, char** argv);

}  // namespace asyncrl::cli
