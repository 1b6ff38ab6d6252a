#include "asyncrl/io/json.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "asyncrl/util/error.h"

namespace asyncrl::io {

struct JsonObject::Fields {
  nlohmann::ordered_json object = nlohmann::ordered_json::object();
};

JsonObject::JsonObject() : fields_(std::make_unique<Fields>()) {}
JsonObject::~JsonObject() = default;
JsonObject::JsonObject(const JsonObject& other) : fields_(std::make_unique<Fields>(*other.fields_)) {}
JsonObject& JsonObject::operator=(const JsonObject& other) {
  if (this != &other) *fields_ = *other.fields_;
  return *this;
}
JsonObject::JsonObject(JsonObject&&) noexcept = default;
JsonObject& JsonObject::operator=(JsonObject&&) noexcept = default;

JsonObject& JsonObject::Add(const std::string& key, const std::string& value) {
  fields_->object[key] = value;
  return *this;
}
JsonObject& JsonObject::Add(const std::string& key, double value) {
  if (std::isfinite(value))
    fields_->object[key] = value;
  else
    fields_->object[key] = nullptr;
  return *this;
}
JsonObject& JsonObject::Add(const std::string& key, int64_t value) {
  fields_->object[key] = value;
  return *this;
}
JsonObject& JsonObject::Add(const std::string& key, uint64_t value) {
  fields_->object[key] = value;
  return *this;
}
JsonObject& JsonObject::Add(const std::string& key, bool value) {
  fields_->object[key] = value;
  return *this;
}
JsonObject& JsonObject::Add(const std::string& key, const std::vector<double>& values) {
  nlohmann::ordered_json array = nlohmann::ordered_json::array();
  for (double v : values) {
    if (std::isfinite(v))
      array.push_back(v);
    else
      array.push_back(nullptr);
  }
  fields_->object[key] = std::move(array);
  return *this;
}

namespace {
// compact, with bytes that are not UTF-8 replaced rather than thrown on (a path can hold any)
std::string Dump(const nlohmann::ordered_json& value) {
  return value.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}
}  // namespace

std::string JsonObject::ToString() const {
  // one key per line, arrays on their key's line: readable, and greppable as `"key": value`
  std::string out = "{\n";
  size_t i = 0;
  for (const auto& [key, value] : fields_->object.items()) {
    out += "  " + Dump(nlohmann::ordered_json(key)) + ": ";
    if (value.is_array()) {
      out += "[";
      for (size_t k = 0; k < value.size(); ++k) out += (k ? ", " : "") + Dump(value[k]);
      out += "]";
    } else {
      out += Dump(value);
    }
    out += ++i < fields_->object.size() ? ",\n" : "\n";
  }
  return out + "}\n";
}

nlohmann::json ReadJsonFile(const std::string& path, bool missing_ok) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (missing_ok && errno == ENOENT) return nullptr;
    throw InputError("cannot read '" + path + "': " + std::strerror(errno));
  }
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw InputError("cannot parse '" + path + "': " + e.what());
  }
}

}  // namespace asyncrl::io
