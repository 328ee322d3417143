#pragma once
#include <cstddef>

namespace tvcast {

// Allocator set-up for a process that makes and frees large frames, images and encodings: freed
// memory stays in the heap for the next one instead of going back to the system, so the next
// frame does not fault its pages in again. Call once at the start of main.
void tuneAllocator();

// The process's resident set now (bytes), after returning the heap's free memory to the system.
std::size_t residentSetBytes();

}  // namespace tvcast
