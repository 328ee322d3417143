#pragma once
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "ooc/block_store.h"

namespace tvcast {

// The block store's manifest.json (docs/out-of-core.md): what the store holds and how it was
// built. It carries its own checksum, and every entry is checked when it is read: a file's name
// is the one its modality, span and octree path give (so reads stay inside the store), bounds lie
// in the grid, spans cover the frames.
struct StoreManifest {
  static constexpr const char* kFormat = "tvcast-block-store";
  int encoderVersion = BlockStore::kEncoderVersion;
  std::string tvcastVersion = TVCAST_VERSION;
  std::string fingerprint;
  StoreOptions options;
  double buildSeconds = 0.0;
  std::vector<StoredModality> modalities;
};

// A store file's name relative to the store: "m<modality>/s<span, 4 digits>/<octree path><suffix>"
// with suffix ".blk", ".base" or ".f<frame, 4 digits>".
std::string storeFileName(std::size_t modality, std::size_t span, const std::string& path, const std::string& suffix);
std::string sliceSuffix(int frame);

// What a store file says of itself in its header: its name and the block's cell bounds. A read
// checks it against the manifest's entry.
std::string storeFileIdentity(const std::string& name, const glm::ivec3& lo, const glm::ivec3& hi);

// The manifest as written, "manifest_checksum" included (FNV-1a 64 of the rest, dumped compact).
nlohmann::json manifestJson(const StoreManifest& m);

// A part of a store that several processes build (BlockStore::encodeSpans): its modalities with
// the spans it encoded, as the manifest writes them, and back, checked as a manifest's entries are
// except that the spans need not cover the frames (BlockStore::commitBuild checks the whole).
nlohmann::json partJson(const std::vector<StoredModality>& part);
// `spanFrames`: the store's option (0: one span).
std::vector<StoredModality> parsePart(const nlohmann::json& j, const std::string& where, int spanFrames);

// Whether `j` is a tvcast store's manifest at all (its "format"), whatever its version.
bool isStoreManifest(const nlohmann::json& j);

// Parses and checks a manifest whose format, versions and fingerprint the caller has accepted.
// Throws BlockStoreError "<where>: <JSON path>: what is wrong".
StoreManifest parseManifest(const nlohmann::json& j, const std::string& where);

// The checksum check alone: empty when it holds, else what is wrong.
std::string manifestChecksumProblem(const nlohmann::json& j);

}  // namespace tvcast
