#include "memory_tuning.h"

#include <malloc.h>

namespace tvcast {

void tuneAllocator() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // blocks below 32 MiB come from the heap and are reused
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_TOP_PAD, 64 << 20);
}

}  // namespace tvcast
