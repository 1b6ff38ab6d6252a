// summary.json: what a session knew when it ended (DESIGN.md, "A run directory holds").
#pragma once

#include <string>

#include "asyncrl/io/config.h"
#include "asyncrl/runtime/trainer.h"

namespace asyncrl::runtime {

// The JSON text of summary.json for a session's result.
std::string SummaryJson(const io::Config& config, const std::string& model_signature, bool resumed,
                        const TrainResult& result);

// Writes RUN_DIR/summary.json atomically; throws IoError when it cannot.
void WriteSummary(const std::string& run_dir, const io::Config& config, const std::string& model_signature,
                  bool resumed, const TrainResult& result);

}  // namespace asyncrl::runtime
