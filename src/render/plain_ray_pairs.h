#pragma once
#include <cstddef>

#include "render/caster.h"

namespace tvcast {

// A caster's plain rays (plainCasts), cast two at a time by castPlainPair: add() holds a ray until
// the next one comes, finish() casts the last one alone. took(key, result) hears of each ray's
// result, in pairs' order; every result is castScene's, so the order changes no pixel.
template <class Key, class Took>
class PlainRayPairs {
 public:
  PlainRayPairs(const SceneSampler& scene, const RenderSettings& settings, Took took)
      : scene_(scene), settings_(settings), took_(took) {}

  void add(Key key, const IndexRay& ray, SampleRange range) {
    if (!waiting_) {
      key_ = key, ray_ = ray, range_ = range;
      waiting_ = true;
      return;
    }
    const IndexRay* rays[2] = {&ray_, &ray};
    const SampleRange ranges[2] = {range_, range};
    RayResult res[2];
    castPlainPair(scene_, rays, ranges, settings_, res);
    waiting_ = false;
    took_(key_, res[0]);
    took_(key, res[1]);
  }

  void finish() {
    if (!waiting_) return;
    waiting_ = false;
    SceneRay ray;
    ray.modality[0] = ray_;
    took_(key_, castScene(scene_, ray, &range_, settings_));
  }

 private:
  const SceneSampler& scene_;
  const RenderSettings& settings_;
  Took took_;
  bool waiting_ = false;
  Key key_{};
  IndexRay ray_;
  SampleRange range_;
};

}  // namespace tvcast
