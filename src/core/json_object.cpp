#include "core/json_object.h"

#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>

namespace tvcast {

using nlohmann::json;

namespace {
std::string typeName(const json& j) { return j.type_name(); }
std::string show(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

JsonObject::JsonObject(const json& j, std::string path, std::string file)
    : j_(j), path_(std::move(path)), file_(std::move(file)) {
  if (!j_.is_object())
    throw InputError(file_ + ": " + (path_.empty() ? "/" : path_) + ": expected an object, got " + typeName(j_));
}

nlohmann::json readJsonFile(const std::filesystem::path& file, const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) throw InputError(file.string() + ": is a folder, not " + what);
  std::ifstream in(file, std::ios::binary);
  if (!in || !std::filesystem::is_regular_file(file, ec)) throw InputError(file.string() + ": cannot open " + what);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  if (in.bad()) throw InputError(file.string() + ": cannot read " + what);
  return parseJsonText(text, file.string());
}

nlohmann::json parseJsonText(std::string_view text, const std::string& file) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::out_of_range& e) {
    // nlohmann's messages start "[json.exception.<kind>.<id>] "; what follows says it.
    const std::string m = e.what();
    throw InputError(file + ": not valid JSON: a number beyond the range of a double (" +
                     m.substr(m.find(']') == std::string::npos ? 0 : m.find(']') + 2) + ")");
  } catch (const nlohmann::json::exception& e) {
    const std::string m = e.what();
    throw InputError(file + ": not valid JSON: " + m.substr(m.find(']') == std::string::npos ? 0 : m.find(']') + 2));
  }
}

void JsonObject::fail(const std::string& key, const std::string& what) const {
  throw InputError(file_ + ": " + pathOf(key) + ": " + what);
}

std::optional<double> JsonObject::number(const std::string& key, double lo, double hi) {
  used_.insert(key);
  if (!j_.contains(key)) return std::nullopt;
  const json& v = j_.at(key);
  if (!v.is_number()) fail(key, "expected a number, got " + typeName(v));
  const double x = v.get<double>();
  if (!std::isfinite(x) || x < lo || x > hi)
    fail(key, "value " + show(x) + " is out of range [" + show(lo) + ", " + show(hi) + "]");
  return x;
}

double JsonObject::number(const std::string& key, double fallback, double lo, double hi) {
  return number(key, lo, hi).value_or(fallback);
}

std::optional<int> JsonObject::integer(const std::string& key, int lo, int hi) {
  used_.insert(key);
  if (!j_.contains(key)) return std::nullopt;
  const json& v = j_.at(key);
  if (!v.is_number_integer()) fail(key, "expected an integer, got " + typeName(v));
  const auto x = v.get<long long>();
  if (x < lo || x > hi)
    fail(key, "value " + std::to_string(x) + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return int(x);
}

int JsonObject::integer(const std::string& key, int fallback, int lo, int hi) {
  return integer(key, lo, hi).value_or(fallback);
}

std::optional<bool> JsonObject::boolean(const std::string& key) {
  used_.insert(key);
  if (!j_.contains(key)) return std::nullopt;
  const json& v = j_.at(key);
  if (!v.is_boolean()) fail(key, "expected true or false, got " + typeName(v));
  return v.get<bool>();
}

std::optional<std::string> JsonObject::string(const std::string& key) {
  used_.insert(key);
  if (!j_.contains(key)) return std::nullopt;
  const json& v = j_.at(key);
  if (!v.is_string()) fail(key, "expected a string, got " + typeName(v));
  return v.get<std::string>();
}

std::optional<std::string> JsonObject::choice(const std::string& key, const std::vector<std::string>& choices) {
  auto s = string(key);
  if (!s) return s;
  for (const auto& c : choices)
    if (*s == c) return s;
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  fail(key, "unknown value '" + *s + "' (expected one of: " + list + ")");
}

std::optional<glm::dvec3> JsonObject::vec3(const std::string& key) {
  used_.insert(key);
  if (!j_.contains(key)) return std::nullopt;
  const json& v = j_.at(key);
  if (!v.is_array() || v.size() != 3) fail(key, "expected an array of 3 numbers");
  glm::dvec3 out;
  for (int i = 0; i < 3; ++i) {
    if (!v[std::size_t(i)].is_number()) fail(key, "expected an array of 3 numbers");
    out[i] = v[std::size_t(i)].get<double>();
    // Points, directions and colours of a study: nothing in one lies 10 km away.
    if (!std::isfinite(out[i]) || std::abs(out[i]) > kMaxCoordinate)
      fail(key, "expected numbers within ±" + std::to_string(int(kMaxCoordinate)) + " (mm for points)");
  }
  return out;
}

std::optional<JsonObject> JsonObject::object(const std::string& key) {
  used_.insert(key);
  if (!j_.contains(key)) return std::nullopt;
  return JsonObject(j_.at(key), pathOf(key), file_);
}

const json* JsonObject::raw(const std::string& key) {
  used_.insert(key);
  return j_.contains(key) ? &j_.at(key) : nullptr;
}

std::optional<std::vector<std::vector<double>>> JsonObject::rows(const std::string& key, std::size_t width) {
  used_.insert(key);
  if (!j_.contains(key) || width == 0) return std::nullopt;
  const json& v = j_.at(key);
  if (!v.is_array()) fail(key, "expected an array of [" + std::to_string(width) + " numbers] rows");
  std::vector<std::vector<double>> out;
  for (std::size_t r = 0; r < v.size(); ++r) {
    const json& row = v[r];
    const std::string where = key + "/" + std::to_string(r);
    if (!row.is_array() || row.size() != width) fail(where, "expected an array of " + std::to_string(width) + " numbers");
    std::vector<double> vals;
    for (const auto& x : row) {
      if (!x.is_number()) fail(where, "expected numbers, got " + typeName(x));
      vals.push_back(x.get<double>());
      if (!std::isfinite(vals.back())) fail(where, "expected finite numbers");
    }
    out.push_back(std::move(vals));
  }
  return out;
}

void JsonObject::finish() const {
  for (auto it = j_.begin(); it != j_.end(); ++it)
    if (!used_.count(it.key())) fail(it.key(), "unknown key");
}

}  // namespace tvcast
