#include "source_loader.h"

#include "json_object.h"
#include "phantoms.h"

namespace tvcast {

Sequence loadSource(const Study& study, const ModalitySpec& m) {
  JsonObject o(m.source, m.sourcePath, study.file.string());
  if (auto name = o.choice("phantom", {"fireball", "movingball"})) {
    const bool fire = *name == "fireball";
    const int size = o.integer("size", fire ? 100 : 128, 2, kMaxPhantomSize);
    const int frames = o.integer("frames", fire ? 10 : 20, 1, kMaxPhantomFrames);
    o.finish();
    return fire ? makeFireball(size, frames) : makeMovingball(size, frames);
  }
  o.fail("phantom", "missing: a source needs \"phantom\" (fireball or movingball)");
}

}  // namespace tvcast
