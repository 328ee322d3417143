#pragma once
#include <cstddef>
#include <string>

namespace tvcast {

// Memory of this machine and of this process, and sizes as people write them: the one home of
// every memory query and byte size of tvcast.

// Allocator set-up for a process that makes and frees large frames, images and encodings: freed
// memory stays in the heap for the next one instead of going back to the system, so the next
// frame does not fault its pages in again. Call once at the start of main.
void tuneAllocator();

// Returns the heap's free pages to the system (which tuneAllocator's heap keeps): after a build
// whose temporary blocks are not made again, so that they do not stay in the resident set.
void releaseFreeMemory();

// Physical memory of this machine, bytes (16 GiB when the system does not say).
std::size_t physicalMemory();
// The most that the inputs of one run may take: 80 % of physical memory. Larger images or
// requests are refused before anything is allocated.
std::size_t inputMemoryLimit();

// The process's resident set now (bytes), after returning the heap's free memory to the system.
std::size_t residentSetBytes();
// The process's peak resident set so far (bytes).
std::size_t peakResidentSetBytes();

// Sizes as "64M", "2G", "512K", "1.5GiB" or plain bytes; throws std::invalid_argument naming
// `what` (a flag or a JSON path).
std::size_t parseByteSize(const std::string& text, const std::string& what);

}  // namespace tvcast
