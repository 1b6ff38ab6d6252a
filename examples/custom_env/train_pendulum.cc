// A program that trains Pendulum-v1 through the library, without the asyncrl command:
// register the env, load a config, train.
//
//   train_pendulum pendulum_a3c.yaml RUN_DIR [--set key=value]...
#include <asyncrl/io/config.h>
#include <asyncrl/io/run_dir.h>
#include <asyncrl/runtime/trainer.h>
#include <asyncrl/util/error.h>

#include <cstdio>
#include <string>
#include <vector>

#include "pendulum.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s CONFIG.yaml RUN_DIR [--set key=value]...\n", argv[0]);
    return 2;
  }
  try {
    custom_env::RegisterPendulum();  // before the config's env.id is looked up
    std::vector<std::string> overrides;
    for (int i = 3; i + 1 < argc; i += 2) {
      if (std::string(argv[i]) != "--set") throw asyncrl::InputError(std::string("unknown argument ") + argv[i]);
      overrides.emplace_back(argv[i + 1]);
    }
    const asyncrl::io::Config config = asyncrl::io::LoadConfigFile(argv[1], overrides);
    asyncrl::runtime::CheckRunnable(config);
    asyncrl::runtime::TrainOptions options;
    options.run_dir = argv[2];
    options.config_path = argv[1];
    options.console = asyncrl::runtime::TrainOptions::Console::kPlain;
    const asyncrl::runtime::TrainResult r = asyncrl::runtime::Train(config, options);
    std::printf("%s: %s after %.1f s, %lld env steps; final mean100 %.1f%s\n", config.env.id.c_str(),
                r.stop_reason.c_str(), r.wall_s, static_cast<long long>(r.global_steps), r.final_mean_return_100,
                r.solved ? " (solved)" : "");
    return asyncrl::runtime::ExitCode(r);
  } catch (const asyncrl::InputError& e) {
    std::fprintf(stderr, "train_pendulum: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "train_pendulum: error: %s\n", e.what());
    return 1;
  }
}
