// Transfer: a fresh run starts its network from another run's trained one
// (model.init_from, `asyncrl train --init-from RUN_DIR|CHECKPOINT`).
//
//   names    the layers with parameters are named in model order: the torso's "torso.0",
//            "torso.1", ... (its linear and conv layers, the activations have none),
//            then "lstm" and "head". A layer's shape is its kind and sizes, e.g.
//            "linear 8->128" or "policy_value(4) 128->5", and its parameter count.
//   matching each layer the selection (model.init_layers) takes is loaded when the source
//            has a layer of that name and shape. A group (`all`, `torso`) reports the
//            others as kept fresh (no such layer in the source) or shape mismatch; a layer
//            named on its own must exist in both networks with the same shape. A
//            selection that loads nothing is an error.
//   taken    only the parameters: the optimizer statistics, counters, RNG and replay of
//            the new run start fresh, and the source's config is not otherwise used.
//   freeze   model.freeze: the parameter ranges of loaded layers whose gradient the
//            runtime zeroes before clipping, so their parameters never change.
//   record   the resolved config names the checkpoint file read (model.init_from),
//            summary.json the source run and checkpoint (AddTransferSummary).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "asyncrl/io/config.h"
#include "asyncrl/io/run_dir.h"
#include "asyncrl/nn/model.h"

namespace asyncrl::runtime {

// A layer with parameters and where they lie in the model's flat buffer.
struct NamedLayer {
  std::string name;   // "torso.0", "lstm", "head"
  std::string shape;  // "linear 8->128"; equal shapes have interchangeable parameters
  size_t offset = 0;  // first parameter in Model::params()
  size_t count = 0;   // number of parameters
};

// The layers of a model that have parameters, in model order.
std::vector<NamedLayer> NamedLayers(const nn::Model& model);

enum class LayerFate {
  kLoaded,    // taken from the source
  kFresh,     // not selected, or the source has no layer of that name: initialised as usual
  kMismatch,  // selected by a group, but the source's layer of that name has another shape
};

struct LayerMatch {
  NamedLayer target;
  LayerFate fate = LayerFate::kFresh;
  std::string source_shape;  // of the source's layer of the same name; empty when none
  size_t source_offset = 0;  // of that layer in the source's parameters
  bool selected = false;     // in model.init_layers
  // "torso.0  linear 8->128 (1152 params): loaded"
  std::string Line() const;
};

// Matches target layers to source layers by name and shape under a selection (entries
// `all`, `torso`, or layer names). Throws InputError for a name that is no layer of the
// target, a named layer the source lacks or has in another shape, or nothing loaded.
std::vector<LayerMatch> MatchLayers(const std::vector<NamedLayer>& target, const std::vector<NamedLayer>& source,
                                    const std::vector<std::string>& selection);

// A half-open range [begin, end) of parameter indices.
struct ParamRange {
  size_t begin = 0;
  size_t end = 0;
};

// The parameter ranges of the layers a list names (layer names or `torso`, `all`), in
// model order. Throws InputError naming an entry that is no layer of the model.
std::vector<ParamRange> LayerRanges(const std::vector<NamedLayer>& layers, const std::vector<std::string>& names,
                                    const std::string& key);

// What a fresh run loads from its source.
struct TransferPlan {
  std::string checkpoint;  // the checkpoint file read
  std::string source_run;  // the source run's id (its directory's name); empty for a loose file
  std::string source_algo, source_env;
  int64_t source_steps = 0;  // global steps of the source at that checkpoint
  std::vector<LayerMatch> layers;
  std::vector<float> source_params;
  std::vector<ParamRange> frozen;  // model.freeze in the target's parameters
  // one line per layer, then one for the frozen layers when there are any
  std::vector<std::string> Lines() const;
};

// Reads config.model.init_from (a run directory's newest valid checkpoint, or a checkpoint
// file), builds the source's network from its config and matches it against target.
// Throws InputError for a missing path, a damaged checkpoint, anything MatchLayers
// rejects, and a frozen layer that is not loaded.
TransferPlan PlanTransfer(const io::Config& config, const nn::Model& target);
// The same against the network the config builds; for `asyncrl train` to check before it
// creates the run directory. Does nothing when model.init_from is empty.
void CheckTransfer(const io::Config& config);

// Copies the loaded layers of a plan into model's parameters.
void ApplyTransfer(const TransferPlan& plan, nn::Model& model);

// The trainer's hook for a fresh run, after Model::Init: when model.init_from is set,
// plans, applies, and appends the plan's lines to *notes. Throws as PlanTransfer.
void InitFromSource(const io::Config& config, nn::Model& model, std::vector<std::string>* notes);

// model.freeze as parameter ranges of model (fresh and resumed runs alike); empty when
// nothing is frozen.
std::vector<ParamRange> FrozenRanges(const io::Config& config, const nn::Model& model);

// Zeroes the frozen ranges of a gradient; the runtime calls it before clipping, so the
// clip norm is that of the parameters that learn.
inline void ZeroFrozen(float* grad, std::span<const ParamRange> frozen) {
  for (const ParamRange& r : frozen) {
    for (size_t i = r.begin; i < r.end; ++i) grad[i] = 0.0f;
  }
}

// model.init_from as config.yaml records it: a run directory becomes the absolute path of
// its newest valid checkpoint, a file its absolute path; empty and missing paths stay as
// they are (PlanTransfer reports them).
std::string ResolveInitFrom(const std::string& init_from);

// summary.json fields of a transfer (none when model.init_from is empty): init_from (the
// checkpoint), init_from_run (the source run's id), init_layers, freeze.
void AddTransferSummary(io::JsonObject& summary, const io::Config& config);

}  // namespace asyncrl::runtime
