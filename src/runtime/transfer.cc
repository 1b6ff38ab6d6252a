#include "asyncrl/runtime/transfer.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>

#include "asyncrl/nn/layers.h"
#include "asyncrl/runtime/eval.h"
#include "asyncrl/runtime/factory.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/strings.h"

namespace asyncrl::runtime {
namespace fs = std::filesystem;

namespace {

bool IsTorso(const std::string& name) { return name.rfind("torso.", 0) == 0; }

// whether a selection entry takes the layer: a group (all, torso) or its own name
bool Takes(const std::string& entry, const std::string& name) {
  return entry == "all" || (entry == "torso" && IsTorso(name)) || entry == name;
}

std::string JoinNames(const std::vector<NamedLayer>& layers) {
  std::string out;
  for (const NamedLayer& l : layers) out += (out.empty() ? "" : ", ") + l.name;
  return out;
}

std::string JoinList(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// every entry of a list names a group or a layer of the model
void CheckEntries(const std::vector<NamedLayer>& layers, const std::vector<std::string>& entries,
                  const std::string& key) {
  for (const std::string& e : entries) {
    if (e == "all" || e == "torso") continue;
    const bool known = std::any_of(layers.begin(), layers.end(), [&](const NamedLayer& l) { return l.name == e; });
    if (!known) {
      throw InputError(
          Format(key, ": '", e, "' is no layer of this network (its layers: ", JoinNames(layers), "; or all, torso)"));
    }
  }
}

// the run whose checkpoints/ folder holds the file, else empty
std::string RunIdOf(const std::string& checkpoint) {
  const fs::path p(checkpoint);
  if (p.parent_path().filename() != "checkpoints") return "";
  return p.parent_path().parent_path().filename().string();
}

std::unique_ptr<nn::Model> BuildModel(const io::Config& config) {
  const std::unique_ptr<env::Env> env = MakeEnv(config);
  const env::Space& actions = env->action_space();
  return std::make_unique<nn::Model>(MakeModelSpec(config, actions), nn::Shape{env->observation_space().shape},
                                     actions.discrete() ? actions.n : actions.Size());
}

}  // namespace

std::vector<NamedLayer> NamedLayers(const nn::Model& model) {
  std::vector<NamedLayer> out;
  size_t offset = 0;
  int torso = 0;
  for (size_t i = 0; i < model.num_layers(); ++i) {
    const nn::Layer& layer = model.layer(i);
    const size_t count = layer.num_params();
    if (count > 0) {
      NamedLayer l;
      // the head is the last layer; an LSTM is the one between torso and head
      const bool head = i + 1 == model.num_layers();
      const bool lstm = !head && model.recurrent() && i + 2 == model.num_layers();
      l.name = head ? "head" : lstm ? "lstm" : Format("torso.", torso++);
      l.shape = layer.Describe();
      if (l.shape.find("->") == std::string::npos)
        l.shape += Format(" ", layer.input_rows(), "->", layer.output_rows());
      l.offset = offset;
      l.count = count;
      out.push_back(l);
    }
    offset += count;
  }
  return out;
}

std::string LayerMatch::Line() const {
  std::string line = Format(target.name, "  ", target.shape, " (", target.count, " params): ");
  switch (fate) {
    case LayerFate::kLoaded:
      return line + "loaded";
    case LayerFate::kMismatch:
      return line + "shape mismatch, kept fresh (the source's is " + source_shape + ")";
    case LayerFate::kFresh:
      break;
  }
  if (!selected) return line + "kept fresh (not in model.init_layers)";
  return line + "kept fresh (the source has no " + target.name + ")";
}

std::vector<LayerMatch> MatchLayers(const std::vector<NamedLayer>& target, const std::vector<NamedLayer>& source,
                                    const std::vector<std::string>& selection) {
  CheckEntries(target, selection, "model.init_layers");
  std::map<std::string, const NamedLayer*> by_name;
  for (const NamedLayer& s : source) by_name[s.name] = &s;
  std::vector<LayerMatch> out;
  bool any = false;
  for (const NamedLayer& t : target) {
    LayerMatch m;
    m.target = t;
    bool by_own_name = false;
    for (const std::string& e : selection) {
      m.selected = m.selected || Takes(e, t.name);
      by_own_name = by_own_name || e == t.name;
    }
    const auto it = by_name.find(t.name);
    const NamedLayer* s = it == by_name.end() ? nullptr : it->second;
    if (s != nullptr) {
      m.source_shape = Format(s->shape, " (", s->count, " params)");
      m.source_offset = s->offset;
    }
    const bool same = s != nullptr && s->shape == t.shape && s->count == t.count;
    if (by_own_name && s == nullptr) {
      throw InputError(Format("model.init_layers: the source network has no layer ", t.name,
                              " (its layers: ", JoinNames(source), ")"));
    }
    if (by_own_name && !same) {
      throw InputError(Format("model.init_layers: ", t.name, " is ", t.shape, " (", t.count, " params) here but ",
                              m.source_shape, " in the source"));
    }
    if (m.selected && same) {
      m.fate = LayerFate::kLoaded;
      any = true;
    } else if (m.selected && s != nullptr) {
      m.fate = LayerFate::kMismatch;
    }
    out.push_back(m);
  }
  if (!any) {
    std::string why;
    for (const LayerMatch& m : out) {
      if (m.selected) why += (why.empty() ? "" : "; ") + m.Line();
    }
    throw InputError("model.init_layers: [" + JoinList(selection) + "] matches no layer of the source network" +
                     (why.empty() ? "" : " (" + why + ")"));
  }
  return out;
}

std::vector<ParamRange> LayerRanges(const std::vector<NamedLayer>& layers, const std::vector<std::string>& names,
                                    const std::string& key) {
  CheckEntries(layers, names, key);
  std::vector<ParamRange> out;
  for (const NamedLayer& l : layers) {
    const bool named = std::any_of(names.begin(), names.end(), [&](const std::string& e) { return Takes(e, l.name); });
    if (named) out.push_back({l.offset, l.offset + l.count});
  }
  return out;
}

std::vector<std::string> TransferPlan::Lines() const {
  std::vector<std::string> lines;
  const std::string from = source_run.empty() ? checkpoint : source_run + " (" + checkpoint + ")";
  lines.push_back(Format("init from ", from, ": ", source_algo, " on ", source_env, ", ", source_steps, " env steps"));
  for (const LayerMatch& m : layers) lines.push_back("init " + m.Line());
  if (!frozen.empty()) {
    size_t n = 0;
    for (const ParamRange& r : frozen) n += r.end - r.begin;
    lines.push_back(
        Format("frozen (model.freeze): ", frozen.size(), frozen.size() == 1 ? " layer, " : " layers, ", n, " params"));
  }
  return lines;
}

TransferPlan PlanTransfer(const io::Config& config, const nn::Model& target) {
  const std::string& from = config.model.init_from;
  if (from.empty()) throw InternalError("PlanTransfer without model.init_from");
  Policy source;
  try {
    source = LoadPolicy(from);
  } catch (const InputError& e) {
    throw InputError(std::string("model.init_from: ") + e.what());
  }
  const std::string what = "model.init_from: checkpoint " + source.checkpoint_path;
  std::unique_ptr<nn::Model> source_model;
  try {
    source_model = BuildModel(source.config);
  } catch (const InputError& e) {
    throw InputError(what + ": its network cannot be built here: " + e.what());
  }
  if (source_model->num_params() != source.params.size()) {
    throw InputError(
        Format(what, ": has ", source.params.size(), " parameters, its config's network ", source_model->num_params()));
  }
  TransferPlan plan;
  plan.checkpoint = source.checkpoint_path;
  plan.source_run = source.run_dir.empty() ? RunIdOf(source.checkpoint_path)
                                           : fs::path(source.run_dir).lexically_normal().filename().string();
  if (plan.source_run.empty() && !source.run_dir.empty()) {  // "runs/x/" ends in an empty name
    plan.source_run = fs::path(source.run_dir).lexically_normal().parent_path().filename().string();
  }
  plan.source_algo = source.header.algo;
  plan.source_env = source.header.env_id;
  plan.source_steps = source.header.global_steps;
  const std::vector<NamedLayer> target_layers = NamedLayers(target);
  plan.layers = MatchLayers(target_layers, NamedLayers(*source_model), config.model.init_layers);
  plan.frozen = LayerRanges(target_layers, config.model.freeze, "model.freeze");
  for (const LayerMatch& m : plan.layers) {
    const bool frozen = std::any_of(config.model.freeze.begin(), config.model.freeze.end(),
                                    [&](const std::string& e) { return Takes(e, m.target.name); });
    if (frozen && m.fate != LayerFate::kLoaded) {
      throw InputError("model.freeze: " + m.target.name + " is frozen but not loaded from model.init_from (" +
                       m.Line() + ")");
    }
  }
  plan.source_params = std::move(source.params);
  return plan;
}

void CheckTransfer(const io::Config& config) {
  if (config.model.init_from.empty()) return;
  PlanTransfer(config, *BuildModel(config));
}

void ApplyTransfer(const TransferPlan& plan, nn::Model& model) {
  for (const LayerMatch& m : plan.layers) {
    if (m.fate != LayerFate::kLoaded) continue;
    ASYNCRL_CHECK_LE(m.target.offset + m.target.count, model.num_params());
    ASYNCRL_CHECK_LE(m.source_offset + m.target.count, plan.source_params.size());
    std::memcpy(model.params() + m.target.offset, plan.source_params.data() + m.source_offset,
                m.target.count * sizeof(float));
  }
}

void InitFromSource(const io::Config& config, nn::Model& model, std::vector<std::string>* notes) {
  if (config.model.init_from.empty()) return;
  const TransferPlan plan = PlanTransfer(config, model);
  ApplyTransfer(plan, model);
  if (notes != nullptr) {
    for (const std::string& line : plan.Lines()) notes->push_back(line);
  }
}

std::vector<ParamRange> FrozenRanges(const io::Config& config, const nn::Model& model) {
  if (config.model.freeze.empty()) return {};
  return LayerRanges(NamedLayers(model), config.model.freeze, "model.freeze");
}

std::string ResolveInitFrom(const std::string& init_from) {
  std::error_code ec;
  if (init_from.empty() || !fs::exists(init_from, ec)) return init_from;
  std::string path = init_from;
  if (fs::is_directory(init_from, ec)) {
    try {
      path = LoadPolicy(init_from).checkpoint_path;
    } catch (const InputError& e) {
      throw InputError(std::string("model.init_from: ") + e.what());
    }
  }
  const fs::path absolute = fs::absolute(path, ec);
  return ec ? path : absolute.lexically_normal().string();
}

void AddTransferSummary(io::JsonObject& summary, const io::Config& config) {
  if (config.model.init_from.empty()) return;
  summary.Add("init_from", config.model.init_from)
      .Add("init_from_run", RunIdOf(config.model.init_from))
      .Add("init_layers", JoinList(config.model.init_layers))
      .Add("freeze", JoinList(config.model.freeze));
}

}  // namespace asyncrl::runtime
