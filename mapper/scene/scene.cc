#include "mapper/scene/scene.h"

namespace deepaat {

size_t Scene::NumObservations() const {
  size_t num = 0;
  for (const Track& track : tracks) num += track.observations.size();
  return num;
}

}  // namespace deepaat
