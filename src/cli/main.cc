#include "asyncrl/cli/cli.h"
#include "asyncrl/runtime/distributed.h"

int main(int argc, char** argv) {
  // under mpirun or srun: one rank of a multi-process job (runtime/distributed.h); otherwise nothing
  asyncrl::runtime::InitWorld(&argc, &argv);
  const int code = asyncrl::cli::Main(argc, argv);
  asyncrl::runtime::FinalizeWorld(code);
  return code;
}
