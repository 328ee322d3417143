#pragma once
#include <nlohmann/json.hpp>
#include <string>

namespace tvcast {

// A self-contained page that plays an animation (index.html beside its frames): its script and
// style inline, nothing fetched from the network; it shows the PNG frames named in `data`. Play
// and pause (space), step (arrows, buttons), speed, real frame durations, a time slider labelled
// with the frames' real times, the colour bars with their value ranges and the study's settings.
//
// `data`: {"title", "frames": [{"file", "start_s", "duration_s", "label", "bars"}], "bars":
// [[{"label", "units", "lo", "hi", "gradient": [css colours]}]] (one set per transfer-function
// state; a frame's "bars" indexes it), "fps", "settings": [[name, text]], "video": file or null,
// "timings": null or {"preprocess_s", "frames_s": [...]}}.
std::string viewerPage(const nlohmann::json& data);

}  // namespace tvcast
