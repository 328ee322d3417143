// tvcast._core: the Python module's native part (pybind11). Study and Modality over the same
// study schema, loaders and renderers as the command line; python/tvcast/__init__.py adds the
// nibabel conveniences. Errors in the inputs raise ValueError with the command line's message.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cstring>
#include <optional>
#include <string>

#include "array_source.h"
#include "bench.h"
#include "command_line.h"
#include "core/json_object.h"
#include "ooc_bench.h"
#include "output/animation.h"
#include "study_info.h"
#include "study_loader.h"

namespace py = pybind11;

namespace tvcast::python {

namespace {

// JSON between Python and C++ through Python's own json module (dicts, lists, numbers, strings).
nlohmann::json toJson(const py::handle& obj, const std::string& what) {
  const py::object dumps = py::module_::import("json").attr("dumps");
  std::string text;
  try {
    text = dumps(obj, py::arg("allow_nan") = false).cast<std::string>();
  } catch (const py::error_already_set& e) {
    throw std::invalid_argument(what + ": not JSON data (" + std::string(py::str(e.value())) + ")");
  }
  return nlohmann::json::parse(text);
}

py::object toPython(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

// A modality made in Python: its frames (read from the array), kind and transfer function.
struct ArrayModality {
  std::string name, kind;
  nlohmann::json transferFunction;  // null: the kind's preset
  Sequence sequence;
};

class PyStudy {
 public:
  PyStudy(Study spec, SourceArrays arrays) : spec_(std::move(spec)), arrays_(std::move(arrays)) {}

  // Read on first use, then kept (sources, registrations, regions).
  const LoadedStudy& loaded() {
    if (!loaded_) {
      py::gil_scoped_release release;
      loaded_ = loadStudy(spec_, &arrays_);
    }
    return *loaded_;
  }
  const Study& spec() const { return spec_; }

 private:
  Study spec_;
  SourceArrays arrays_;
  std::optional<LoadedStudy> loaded_;
};

// The study with the keyword arguments of render/bench applied.
LoadedStudy withSettings(PyStudy& s, const std::optional<std::string>& method,
                         const std::optional<std::pair<int, int>>& size, int threads) {
  LoadedStudy d = s.loaded();
  if (method) d.study.render.method = methodNamed(*method, "method");
  if (size) {
    const auto [w, h] = *size;
    if (w < 1 || h < 1 || w > kMaxImageSide || h > kMaxImageSide)
      throw std::invalid_argument("size: expected (width, height) of 1 to " + std::to_string(kMaxImageSide) + " pixels");
    d.study.width = w;
    d.study.height = h;
  }
  if (threads < 0) throw std::invalid_argument("threads: expected 0 (all cores) or more");
  d.study.render.threads = threads;
  return d;
}

// frames=None | int | range(a, b) (step 1) as an inclusive first..last.
std::pair<int, int> frameRange(const py::object& frames, int count) {
  if (frames.is_none()) return {0, count - 1};
  int first = 0, last = 0;
  if (py::isinstance<py::int_>(frames)) {
    first = last = frames.cast<int>();
    if (first < 0) first = last = first + count;  // Python's negative index
  } else if (py::isinstance(frames, py::module_::import("builtins").attr("range"))) {
    const py::object slice = py::module_::import("builtins").attr("slice");
    const py::object r = slice(frames.attr("start"), frames.attr("stop"), frames.attr("step")).attr("indices")(count);
    const auto t = r.cast<std::tuple<int, int, int>>();
    if (std::get<2>(t) != 1) throw std::invalid_argument("frames: a range must have step 1");
    first = std::get<0>(t);
    last = std::get<1>(t) - 1;
    if (last < first) throw std::invalid_argument("frames: the range holds no frame of the study's " + std::to_string(count));
  } else {
    throw py::type_error("frames: expected None, an int or a range");
  }
  if (first < 0 || last >= count)
    throw std::invalid_argument("frames: frame " + std::to_string(first < 0 ? first : last) + " is outside the study's frames 0.." +
                                std::to_string(count - 1));
  return {first, last};
}

py::array render(PyStudy& s, const std::optional<std::string>& method, const py::object& frames,
                 const std::optional<std::pair<int, int>>& size, int threads, const py::object& progress,
                 const py::object& dtype, const std::optional<bool>& annotations) {
  LoadedStudy d = withSettings(s, method, size, threads);
  if (annotations) d.study.output.annotations = *annotations;
  const py::dtype dt = py::dtype::from_args(dtype);
  const bool asFloat = dt.kind() == 'f' && dt.itemsize() == 4;
  if (!asFloat && !(dt.kind() == 'u' && dt.itemsize() == 1))
    throw std::invalid_argument("dtype: expected numpy.uint8 (the PNG frames) or numpy.float32 (premultiplied RGBA)");
  const auto [first, last] = frameRange(frames, d.frames());
  const int n = last - first + 1, w = d.study.width, h = d.study.height;
  py::array out = asFloat ? py::array(py::array_t<float>({n, h, w, 4})) : py::array(py::array_t<std::uint8_t>({n, h, w, 4}));
  char* base = static_cast<char*>(out.mutable_data());
  const std::size_t pixels = std::size_t(w) * std::size_t(h), frameBytes = pixels * 4 * (asFloat ? sizeof(float) : 1);
  const bool report = !progress.is_none();
  int done = 0;
  const FrameSink sink = [&](int f, const Image& image, const FrameStats&) {
    char* dst = base + std::size_t(f - first) * frameBytes;
    if (asFloat) {
      static_assert(sizeof(Rgba) == 4 * sizeof(float));
      std::memcpy(dst, image.pixels.data(), frameBytes);
    } else {
      const std::vector<unsigned char> rgb = frameRgb8(d, f, image);
      for (std::size_t p = 0; p < pixels; ++p) {
        std::memcpy(dst + 4 * p, rgb.data() + 3 * p, 3);
        dst[4 * p + 3] = char(255);
      }
    }
    ++done;
    py::gil_scoped_acquire gil;  // Ctrl-C, and the caller's progress callback
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (report) progress(done, n);
  };
  {
    py::gil_scoped_release release;
    renderStudyFrames(d, first, last, 0, sink);
  }
  return out;
}

std::vector<Method> methodList(const py::object& methods) {
  if (methods.is_none() || (py::isinstance<py::str>(methods) && methods.cast<std::string>() == "all"))
    return {std::begin(kAllMethods), std::end(kAllMethods)};
  std::vector<std::string> names;
  if (py::isinstance<py::str>(methods)) names.push_back(methods.cast<std::string>());
  else names = methods.cast<std::vector<std::string>>();
  std::vector<Method> out;
  for (const auto& m : names) out.push_back(methodNamed(m, "methods"));
  return out;
}

py::object bench(PyStudy& s, const py::object& methods, int repeat, const std::optional<std::pair<int, int>>& size,
                 int threads) {
  const LoadedStudy d = withSettings(s, std::nullopt, size, threads);
  if (repeat < 1 || repeat > 100) throw std::invalid_argument("repeat: expected 1 to 100");
  BenchOptions opt;
  opt.methods = methodList(methods);
  opt.repeat = repeat;
  nlohmann::json j;
  {
    py::gil_scoped_release release;
    j = d.study.outOfCore ? runOutOfCoreBench(d, opt, 0).toJson() : runBench(d, opt).toJson();
  }
  return toPython(j);
}

Study parseDict(const py::handle& d, const std::optional<std::filesystem::path>& baseDir) {
  const std::filesystem::path base = baseDir ? std::filesystem::absolute(*baseDir) : std::filesystem::current_path();
  return Study::parse(toJson(d, "the study dict"), base / "<dict>");
}

SourceArrays arraysOf(const std::optional<std::map<std::string, const ArrayModality*>>& arrays) {
  SourceArrays out;
  if (arrays)
    for (const auto& [name, m] : *arrays) {
      if (!m) throw std::invalid_argument("arrays: '" + name + "' is None, expected a tvcast.Modality");
      out.emplace(name, m->sequence);
    }
  return out;
}

py::array worldFromIndexArray(const glm::dmat4& m) {
  py::array_t<double> out({4, 4});
  auto v = out.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v(r, c) = m[c][r];
  return out;
}

void bindModality(py::module_& m) {
  py::class_<ArrayModality>(m, "Modality", "One modality's frames on its own grid, made in Python.")
      .def_static(
          "from_array",
          [](const py::array& data, const py::array& affine, const std::string& kind, std::optional<std::vector<double>> frameTimes,
             std::optional<std::vector<double>> frameDurations, const py::object& transferFunction, const std::string& name) {
            if (!parseModalityKind(kind)) throw std::invalid_argument("kind: unknown modality kind '" + kind + "'");
            ArrayModality a{name, kind, nullptr, sequenceFromArray(name, data, affine, frameTimes, frameDurations)};
            if (!transferFunction.is_none()) a.transferFunction = toJson(transferFunction, "transfer_function");
            return a;
          },
          py::arg("data"), py::arg("affine"), py::kw_only(), py::arg("kind") = "SPECT", py::arg("frame_times") = py::none(),
          py::arg("frame_durations") = py::none(), py::arg("transfer_function") = py::none(), py::arg("name") = "modality",
          R"(A modality from a numpy array.

data: 3D (x, y, z) or 4D (x, y, z, t) numbers, as nibabel's img.dataobj (any strides; read in
  place, frame by frame, when rendering, so do not change it afterwards).
affine: 4x4 index-to-RAS+ mm (nibabel's img.affine); tvcast works in LPS mm, as ITK.
kind: MR, CT, SPECT, PET or fMRI (the presets of the transfer function).
frame_times, frame_durations: seconds per frame (default 0, 1, 2, ...; durations the gaps).
transfer_function: a dict as a study's "transfer_function" (default: the kind's preset).
name: the modality's name in the study.
Raises ValueError on bad arrays (ndim, NaN or infinite values, a singular or non-finite affine).)")
      .def_readonly("name", &ArrayModality::name)
      .def_readonly("kind", &ArrayModality::kind)
      .def_property_readonly("transfer_function", [](const ArrayModality& a) { return toPython(a.transferFunction); })
      .def_property_readonly("shape",
                             [](const ArrayModality& a) {
                               const Dims d = a.sequence.dims();
                               return py::make_tuple(d.x, d.y, d.z, a.sequence.frameCount());
                             })
      .def_property_readonly("voxel_type", [](const ArrayModality& a) { return toString(a.sequence.type()); })
      .def_property_readonly("value_range",
                             [](const ArrayModality& a) {
                               const ValueRange r = a.sequence.valueRange();
                               return py::make_tuple(r.lo, r.hi);
                             })
      .def_property_readonly("frame_times",
                             [](const ArrayModality& a) {
                               std::vector<double> t;
                               for (const auto& f : a.sequence.timing()) t.push_back(f.start_s);
                               return t;
                             })
      .def_property_readonly("world_from_index", [](const ArrayModality& a) { return worldFromIndexArray(a.sequence.worldFromIndex()); },
                             "4x4, index space (voxel centres at integers) to LPS mm")
      .def("__repr__", [](const ArrayModality& a) {
        const Dims d = a.sequence.dims();
        return "<tvcast.Modality '" + a.name + "' " + a.kind + " " + std::to_string(d.x) + "x" + std::to_string(d.y) + "x" +
               std::to_string(d.z) + ", " + std::to_string(a.sequence.frameCount()) + " frames>";
      });
}

void bindStudy(py::module_& m) {
  py::class_<PyStudy>(m, "Study", "A study: modalities, fusion, regions, camera, render settings (the study JSON's schema).")
      .def_static("load", [](const std::filesystem::path& path) { return PyStudy(Study::load(path), {}); }, py::arg("path"),
                  "Reads a study JSON file (relative sources resolve against its folder).")
      .def_static(
          "from_dict",
          [](const py::dict& d, const std::optional<std::filesystem::path>& baseDir,
             const std::optional<std::map<std::string, const ArrayModality*>>& arrays) {
            return PyStudy(parseDict(d, baseDir), arraysOf(arrays));
          },
          py::arg("d"), py::kw_only(), py::arg("base_dir") = py::none(), py::arg("arrays") = py::none(),
          R"(A study from a dict of the study JSON's schema. Relative paths resolve against base_dir
(default: the current folder). A source {"array": NAME} takes the modality arrays[NAME].)")
      .def_property_readonly("name", [](PyStudy& s) { return s.spec().name; })
      .def_property_readonly("size", [](PyStudy& s) { return py::make_tuple(s.spec().width, s.spec().height); })
      .def_property_readonly("modalities",
                             [](PyStudy& s) {
                               std::vector<std::string> names;
                               for (const auto& m : s.spec().modalities) names.push_back(m.name);
                               return names;
                             })
      .def_property_readonly("frame_count", [](PyStudy& s) { return s.loaded().frames(); })
      .def("render", &render, py::kw_only(), py::arg("method") = py::none(), py::arg("frames") = py::none(),
           py::arg("size") = py::none(), py::arg("threads") = 0, py::arg("progress") = py::none(),
           py::arg("dtype") = py::module_::import("numpy").attr("uint8"), py::arg("annotations") = py::none(),
           R"(Renders frames; returns (frames, height, width, 4).

method: bf-sl1, bf-sl2, coh-sl1, coh-sl2, coh-sl3 or simul (default: the study's); every method
  gives the same frames.
frames: None (all), an int, or a range (step 1).
size: (width, height) in pixels (default: the study's).
threads: 0 for every core; the frames do not depend on it.
progress: a callable(done, total) called after each frame.
dtype: numpy.uint8, the PNG frames of `tvcast render` (RGB over the background, annotated as the
  study says; alpha 255), or numpy.float32, the premultiplied RGBA as composited (the EXR frames).
annotations: override the study's output.annotations (name, time, colour bars) for uint8 frames.
The GIL is released while rendering; Ctrl-C stops it between frames.)")
      .def("bench", &bench, py::kw_only(), py::arg("methods") = "all", py::arg("repeat") = 1, py::arg("size") = py::none(),
           py::arg("threads") = 0, "Runs `tvcast bench` on the study; returns its JSON record as a dict.")
      .def("info", [](PyStudy& s) { return toPython(studyInfo(s.loaded())); },
           "What `tvcast info` tells (geometry, frames, value ranges, the TRL's Table 1 figures) as a dict.")
      .def("__repr__", [](PyStudy& s) { return "<tvcast.Study '" + s.spec().name + "'>"; });
}

}  // namespace

}  // namespace tvcast::python

PYBIND11_MODULE(_core, m) {
  m.doc() = "tvcast: ray-casting time-varying multimodal volumes with frame-to-frame coherence (native part)";
  m.attr("__version__") = TVCAST_VERSION;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const tvcast::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const tvcast::UsageError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  tvcast::python::bindModality(m);
  tvcast::python::bindStudy(m);
}

