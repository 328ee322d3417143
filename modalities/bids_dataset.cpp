#include "bids_dataset.h"

#include <algorithm>
#include <set>

#include "core/json_object.h"
#include "nifti_loader.h"

namespace fs = std::filesystem;

namespace tvcast {

namespace {

[[noreturn]] void fail(const fs::path& where, const std::string& what) { throw InputError(where.string() + ": " + what); }

// "sub-01_ses-1_task-rest_bold.nii.gz" -> entities {sub: 01, ses: 1, task: rest}, suffix "bold",
// extension ".nii.gz"; false when the name is not of BIDS's form.
bool parseName(const std::string& name, std::map<std::string, std::string>& entities, std::string& suffix, std::string& ext) {
  const auto dot = name.find('.');
  if (dot == std::string::npos) return false;
  ext = name.substr(dot);
  const std::string stem = name.substr(0, dot);
  std::size_t start = 0;
  entities.clear();
  while (true) {
    const auto us = stem.find('_', start);
    const std::string part = stem.substr(start, us == std::string::npos ? std::string::npos : us - start);
    if (us == std::string::npos) {
      suffix = part;
      return !suffix.empty() && suffix.find('-') == std::string::npos;
    }
    const auto dash = part.find('-');
    if (dash == std::string::npos || dash == 0 || dash + 1 == part.size()) return false;
    entities[part.substr(0, dash)] = part.substr(dash + 1);
    start = us + 1;
  }
}

std::string label(const std::string& given, const std::string& prefix) {
  return given.rfind(prefix + "-", 0) == 0 ? given.substr(prefix.size() + 1) : given;
}

void checkDescription(const fs::path& dataset) {
  if (!fs::is_directory(dataset)) fail(dataset, "not a folder (a BIDS dataset is a folder with dataset_description.json)");
  const fs::path d = dataset / "dataset_description.json";
  if (!fs::exists(d)) fail(dataset, "not a BIDS dataset: it has no dataset_description.json");
  const nlohmann::json j = readJsonFile(d, "the BIDS dataset description");
  if (!j.is_object()) fail(d, "expected a JSON object");
  for (const char* key : {"Name", "BIDSVersion"})
    if (!j.contains(key) || !j[key].is_string() || j[key].get<std::string>().empty())
      fail(d, std::string("/") + key + ": missing (a BIDS dataset description gives Name and BIDSVersion)");
}

// The folders a subject's images of `datatype` lie in: sub-X/<datatype> and sub-X/ses-*/<datatype>.
std::vector<fs::path> datatypeFolders(const fs::path& subjectDir, const std::string& datatype) {
  std::vector<fs::path> out;
  if (fs::is_directory(subjectDir / datatype)) out.push_back(subjectDir / datatype);
  std::vector<fs::path> sessions;
  for (const auto& e : fs::directory_iterator(subjectDir))
    if (e.is_directory() && e.path().filename().string().rfind("ses-", 0) == 0) sessions.push_back(e.path());
  std::sort(sessions.begin(), sessions.end());
  for (const auto& s : sessions)
    if (fs::is_directory(s / datatype)) out.push_back(s / datatype);
  return out;
}

// The NIfTI images of the subject with `suffix` in `datatype` whose entities match the query's.
std::vector<BidsImage> findImages(const fs::path& subjectDir, const std::string& datatype, const std::string& suffix,
                                  const std::map<std::string, std::string>& wanted) {
  std::vector<BidsImage> out;
  for (const auto& folder : datatypeFolders(subjectDir, datatype))
    for (const auto& e : fs::directory_iterator(folder)) {
      BidsImage img;
      std::string ext;
      if (!e.is_regular_file() || !parseName(e.path().filename().string(), img.entities, img.suffix, ext)) continue;
      if (img.suffix != suffix || (ext != ".nii" && ext != ".nii.gz")) continue;
      bool match = true;
      for (const auto& [k, v] : wanted) match = match && img.entities.count(k) && img.entities.at(k) == v;
      if (!match) continue;
      img.file = fs::absolute(e.path());
      img.datatype = datatype;
      out.push_back(std::move(img));
    }
  std::sort(out.begin(), out.end(), [](const BidsImage& a, const BidsImage& b) { return a.file < b.file; });
  return out;
}

// The sidecars of `img` by the inheritance principle: every .json from the dataset's top down to
// the image's folder with the same suffix and a subset of its entities, merged deepest last.
void readSidecars(const fs::path& dataset, BidsImage& img) {
  std::vector<fs::path> levels;
  for (fs::path p = img.file.parent_path(); ; p = p.parent_path()) {
    levels.push_back(p);
    if (fs::equivalent(p, dataset) || p == p.parent_path()) break;
  }
  std::reverse(levels.begin(), levels.end());
  for (const auto& level : levels) {
    std::vector<fs::path> here;
    for (const auto& e : fs::directory_iterator(level)) {
      std::map<std::string, std::string> ent;
      std::string suffix, ext;
      if (!e.is_regular_file() || !parseName(e.path().filename().string(), ent, suffix, ext) || ext != ".json") continue;
      if (suffix != img.suffix) continue;
      bool subset = true;
      for (const auto& [k, v] : ent) subset = subset && img.entities.count(k) && img.entities.at(k) == v;
      if (subset) here.push_back(e.path());
    }
    std::sort(here.begin(), here.end(), [](const fs::path& a, const fs::path& b) { return a.string().size() < b.string().size(); });
    for (const auto& f : here) {
      const nlohmann::json j = readJsonFile(f, "the BIDS sidecar");
      if (!j.is_object()) fail(f, "expected a JSON object (a BIDS sidecar)");
      img.sidecar.update(j);
      img.sidecarFiles.push_back(f);
    }
  }
}

std::string listed(const fs::path& dataset, const std::vector<BidsImage>& images) {
  std::string s;
  for (const auto& i : images) s += "\n  " + fs::relative(i.file, dataset).string();
  return s;
}

// Which option would tell `images` apart: the first entity whose values differ.
std::string tellApart(const std::vector<BidsImage>& images) {
  for (const auto& [key, option] : std::vector<std::pair<std::string, std::string>>{
           {"ses", "--session"}, {"task", "--task"}, {"run", "--run"}, {"acq", "(acq)"}, {"trc", "(trc)"}, {"rec", "(rec)"}}) {
    std::set<std::string> values;
    for (const auto& i : images) values.insert(i.entities.count(key) ? i.entities.at(key) : "");
    if (values.size() > 1) return option;
  }
  return "--session, --task or --run";
}

BidsImage selectDynamic(const fs::path& dataset, const fs::path& subjectDir, const BidsQuery& q,
                        const std::map<std::string, std::string>& wanted) {
  std::vector<BidsImage> found;
  std::vector<std::string> kinds = q.datatype ? std::vector<std::string>{*q.datatype} : std::vector<std::string>{"pet", "func"};
  std::string which;
  for (const auto& dt : kinds) {
    std::vector<BidsImage> f = findImages(subjectDir, dt, dt == "pet" ? "pet" : "bold", wanted);
    if (f.empty()) continue;
    if (!found.empty())
      fail(dataset, "sub-" + label(q.subject, "sub") + " has both PET and BOLD images; choose with --modality pet|func");
    found = std::move(f);
    which = dt;
  }
  const std::string what = q.datatype ? (*q.datatype == "pet" ? "PET (pet/*_pet.nii[.gz])" : "BOLD (func/*_bold.nii[.gz])")
                                      : "PET or BOLD (pet/*_pet.nii[.gz], func/*_bold.nii[.gz])";
  if (found.empty()) fail(dataset, "no " + what + " image of sub-" + label(q.subject, "sub") + " matches the options given");
  if (found.size() > 1)
    fail(dataset, std::to_string(found.size()) + " " + (which == "pet" ? "PET" : "BOLD") + " images match; choose with " +
                      tellApart(found) + ":" + listed(dataset, found));
  return found[0];
}

std::optional<BidsImage> selectAnat(const fs::path& dataset, const fs::path& subjectDir, const BidsQuery& q,
                                    const BidsImage& dynamic) {
  if (q.anat == "none") return std::nullopt;
  std::vector<BidsImage> all = findImages(subjectDir, "anat", q.anat, {});
  if (all.empty()) fail(dataset, "no anat/*_" + q.anat + ".nii[.gz] image of sub-" + label(q.subject, "sub") + " (--anat none: the " +
                                     dynamic.datatype + " image alone)");
  // The dynamic image's session first.
  std::vector<BidsImage> same;
  const std::string ses = dynamic.entities.count("ses") ? dynamic.entities.at("ses") : "";
  for (const auto& a : all)
    if ((a.entities.count("ses") ? a.entities.at("ses") : "") == ses) same.push_back(a);
  const std::vector<BidsImage>& pick = same.empty() ? all : same;
  if (pick.size() > 1)
    fail(dataset, std::to_string(pick.size()) + " " + q.anat + " images could be the anatomy of " + dynamic.stem() +
                      " (tvcast takes one; remove the others from a copy, or --anat none):" + listed(dataset, pick));
  return pick[0];
}

}  // namespace

std::string BidsImage::stem() const {
  const std::string n = file.filename().string();
  return n.substr(0, n.find('.'));
}

BidsSelection selectBids(const fs::path& datasetGiven, const BidsQuery& q) {
  const fs::path dataset = fs::absolute(datasetGiven).lexically_normal();
  checkDescription(dataset);
  BidsSelection sel;
  sel.datasetName = readJsonFile(dataset / "dataset_description.json", "the BIDS dataset description")["Name"].get<std::string>();
  if (q.datatype && *q.datatype != "pet" && *q.datatype != "func")
    fail(dataset, "--modality " + *q.datatype + ": expected pet or func");
  const std::string subject = label(q.subject, "sub");
  const fs::path subjectDir = dataset / ("sub-" + subject);
  if (subject.empty() || !fs::is_directory(subjectDir)) {
    std::string have;
    for (const auto& e : fs::directory_iterator(dataset))
      if (e.is_directory() && e.path().filename().string().rfind("sub-", 0) == 0) have += " " + e.path().filename().string();
    fail(dataset, "no subject sub-" + subject + " (the dataset has:" + (have.empty() ? std::string(" none") : have) + ")");
  }
  std::map<std::string, std::string> wanted{{"sub", subject}};
  if (q.session) wanted["ses"] = label(*q.session, "ses");
  if (q.task) wanted["task"] = label(*q.task, "task");
  if (q.run) wanted["run"] = label(*q.run, "run");
  sel.dynamic = selectDynamic(dataset, subjectDir, q, wanted);
  readSidecars(dataset, sel.dynamic);
  sel.anat = selectAnat(dataset, subjectDir, q, sel.dynamic);
  return sel;
}

std::vector<FrameTiming> bidsFrameTiming(const BidsImage& img, int frames) {
  const fs::path where = img.sidecarFiles.empty() ? img.file : img.sidecarFiles.back();
  const bool bold = img.datatype == "func";
  const char* key = bold ? "RepetitionTime" : "FrameTimesStart";
  if (!img.sidecar.contains(key))
    fail(where, std::string("/") + key + ": missing (" +
                    (bold ? "BIDS BOLD gives it, in seconds" : "BIDS PET gives FrameTimesStart and FrameDuration") + ")" +
                    (img.sidecarFiles.empty() ? "; no sidecar applies to the image" : ""));
  return *sidecarFrameTiming(where, img.sidecar, frames);
}

}  // namespace tvcast
