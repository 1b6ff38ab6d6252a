#include "asyncrl/cli/cli.h"

int main(int argc, char** argv) { return asyncrl::cli::Main(argc, argv); }
