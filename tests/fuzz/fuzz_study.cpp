// The study JSON parser: text -> JSON -> Study (every field, region, transfer function).
#include <string_view>

#include "core/json_object.h"
#include "fuzz_target.h"
#include "study/study.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tvcast::fuzz::expectNamedErrors("fuzz.json", [&] {
    const nlohmann::json j = tvcast::parseJsonText(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.json");
    tvcast::Study::parse(j, "fuzz.json");
  });
  return 0;
}
