// JSON files of a run (summary.json, eval.json), written and read with nlohmann-json.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

namespace asyncrl::io {

// A flat JSON object built in insertion order. ToString() prints one key per line:
//   {
//     "solved": true,
//     "wall_s": 12.5,
//     "returns": [500.0, 0.5, null]
//   }
// Non-finite doubles are written as null; doubles always carry a '.' or an exponent
// (500.0), integers never do. A key added twice keeps its first place and the last value.
class JsonObject {
 public:
  JsonObject();
  ~JsonObject();
  JsonObject(const JsonObject& other);
  JsonObject& operator=(const JsonObject& other);
  JsonObject(JsonObject&&) noexcept;
  JsonObject& operator=(JsonObject&&) noexcept;

  JsonObject& Add(const std::string& key, const std::string& value);
  JsonObject& Add(const std::string& key, const char* value) { return Add(key, std::string(value)); }
  JsonObject& Add(const std::string& key, double value);
  JsonObject& Add(const std::string& key, int64_t value);
  JsonObject& Add(const std::string& key, uint64_t value);  // seeds: the full 64-bit range
  JsonObject& Add(const std::string& key, int value) { return Add(key, static_cast<int64_t>(value)); }
  JsonObject& Add(const std::string& key, bool value);
  JsonObject& Add(const std::string& key, const std::vector<double>& values);  // an array; non-finite: null
  std::string ToString() const;

 private:
  struct Fields;
  std::unique_ptr<Fields> fields_;
};

// Parses a JSON file. Throws InputError naming it when it cannot be read or is not JSON;
// with missing_ok a file that does not exist gives a null value instead.
nlohmann::json ReadJsonFile(const std::string& path, bool missing_ok = false);

}  // namespace asyncrl::io
