#pragma once
#include <memory>
#include <new>
#include <utility>
#include <vector>

#include "core/large_allocator.h"

namespace tvcast {

// A LargeAllocator whose value-initialisation (vector::resize(n)) leaves trivial elements
// uninitialised: for large arrays that are written in full right after, often by several threads,
// so the pages are touched once, by the threads that fill them, instead of zeroed first.
template <class T>
struct UninitializedAllocator : LargeAllocator<T> {
  template <class U>
  struct rebind {
    using other = UninitializedAllocator<U>;
  };
  UninitializedAllocator() = default;
  template <class U>
  UninitializedAllocator(const UninitializedAllocator<U>&) noexcept {}
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    if constexpr (sizeof...(Args) == 0) ::new (static_cast<void*>(p)) U;
    else ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

template <class T>
using UninitializedVector = std::vector<T, UninitializedAllocator<T>>;

}  // namespace tvcast
