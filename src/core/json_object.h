#pragma once
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace tvcast {

// An error in an input file: "<file>: <JSON path>: <what>".
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A JSON file's contents. Throws InputError naming the file when it is missing, a folder, or not
// valid JSON (numbers beyond a double's range included); `what` says what the file is for.
nlohmann::json readJsonFile(const std::filesystem::path& file, const std::string& what);
// The same for JSON text read from `file` already.
nlohmann::json parseJsonText(std::string_view text, const std::string& file);

// Strict reading of one JSON object: typed getters with range checks, and finish() refuses the
// keys no getter asked for. Errors name the file and the JSON path (e.g. /render/step_mm).
class JsonObject {
 public:
  JsonObject(const nlohmann::json& j, std::string path, std::string file);

  bool has(const std::string& key) const { return j_.contains(key); }
  std::string pathOf(const std::string& key) const { return path_ + "/" + key; }
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }

  std::optional<double> number(const std::string& key, double lo, double hi);
  double number(const std::string& key, double fallback, double lo, double hi);
  std::optional<int> integer(const std::string& key, int lo, int hi);
  int integer(const std::string& key, int fallback, int lo, int hi);
  std::optional<bool> boolean(const std::string& key);
  std::optional<std::string> string(const std::string& key);
  // One of `choices`, else an error listing them.
  std::optional<std::string> choice(const std::string& key, const std::vector<std::string>& choices);
  // Three finite numbers within ±kMaxCoordinate.
  std::optional<glm::dvec3> vec3(const std::string& key);
  static constexpr double kMaxCoordinate = 1e7;
  std::optional<JsonObject> object(const std::string& key);
  const nlohmann::json* raw(const std::string& key);  // marks the key used; nullptr when absent
  // A list of numbers, each inner list of `width` numbers.
  std::optional<std::vector<std::vector<double>>> rows(const std::string& key, std::size_t width);

  // Throws on keys nobody asked for.
  void finish() const;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

 private:
  const nlohmann::json& j_;
  std::string path_, file_;
  std::set<std::string> used_;
};

}  // namespace tvcast
