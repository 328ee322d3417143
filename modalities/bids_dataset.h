#pragma once
// Finding a subject's images in a BIDS dataset (https://bids-specification.readthedocs.io): the
// 4D PET or BOLD image with its sidecar metadata (the inheritance principle applied), and the
// anatomical image to fuse it over. Reads names and JSON only; never writes into the dataset.
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/sequence.h"

namespace tvcast {

struct BidsQuery {
  std::string subject;                        // "01" or "sub-01"
  std::optional<std::string> session, task, run;
  std::optional<std::string> datatype;        // "pet" or "func"; absent: whichever the subject has
  std::string anat = "T1w";                   // the anatomical suffix; "none": no anatomical image
};

struct BidsImage {
  std::filesystem::path file;                 // absolute
  std::string datatype, suffix;               // e.g. "pet", "pet"; "func", "bold"; "anat", "T1w"
  std::map<std::string, std::string> entities;  // "sub" -> "01", "ses" -> "1", "task" -> "rest", ...
  nlohmann::json sidecar = nlohmann::json::object();  // the applicable sidecars merged, deepest last
  std::vector<std::filesystem::path> sidecarFiles;    // those sidecars, shallowest first
  // The file name without its extension (sub-01_ses-1_pet).
  std::string stem() const;
};

struct BidsSelection {
  std::string datasetName;                    // dataset_description.json's Name
  BidsImage dynamic;
  std::optional<BidsImage> anat;
};

// The images the query selects. Throws InputError naming the dataset (and the file and field)
// when the folder is not a BIDS dataset (no dataset_description.json with Name and BIDSVersion),
// when the subject or an image is missing, or when several images match (they are listed, with
// the option that tells them apart). The anatomical image is taken from the dynamic image's
// session when it has one there, else from the subject's other sessions.
BidsSelection selectBids(const std::filesystem::path& dataset, const BidsQuery& query);

// The dynamic image's frame times from its sidecar: PET's FrameTimesStart and FrameDuration, or
// BOLD's RepetitionTime (frame f at f * TR). `frames`: the image's frame count. Throws InputError
// naming the sidecar and the field when they are missing or do not fit the frames.
std::vector<FrameTiming> bidsFrameTiming(const BidsImage& image, int frames);

}  // namespace tvcast
