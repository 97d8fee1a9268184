// Private to the inversion layer: storage for the arrays of an inversion that keeps its pages
// from one inversion to the next in a thread. The arrays needed only while it runs (the prepared
// points of F, the modes, their remainders and quadratures) come back to the pool; the result's
// arrays (grid, theta, theta', theta'') leave with the result, in storage the pool had, and the
// pool takes new storage for the next inversion from the heap's free lists, where the caller's
// earlier results went. Freed and allocated afresh instead, this memory would give the heap's
// top back to the system, and the next inversion's first touches would be page faults, which are
// slow on virtual machines.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

namespace ctol {

// Each thread has its own pool, so the threaded sweeps' inversions never share a buffer and
// need no lock. A pool keeps at most scratch_kept_bytes (16 MiB: the buffers of an inversion of
// about 150,000 nodes; the NOE at 0.01 s keeps 1.4 MB) in at most scratch_kept_buffers buffers,
// for as long as its thread lives; what does not fit is freed. Buffers of fewer than
// scratch_smallest_kept elements are allocated and freed as usual (they come from the heap's
// free lists, without page faults).
inline constexpr std::size_t scratch_kept_bytes = std::size_t{16} << 20;
inline constexpr std::size_t scratch_kept_buffers = 32;
inline constexpr std::size_t scratch_smallest_kept = 512;

// An empty vector with room for at least `capacity` elements: the smallest buffer of this
// thread's pool that holds them and not more than twice as many, or new storage. T is double
// or int.
template <class T>
std::vector<T> take_scratch(std::size_t capacity);

// Gives the storage of `values` to this thread's pool (or frees it); `values` is left empty.
template <class T>
void give_back_scratch(std::vector<T>& values);

// What this thread's pool holds now (buffers of every type), for the tests.
struct ScratchPoolContents {
  std::size_t buffers = 0;
  std::size_t bytes = 0;
};
ScratchPoolContents scratch_pool_contents();

// A std::vector<T> whose storage goes back to this thread's pool when it is destroyed. It is
// used as the vector it is (data(), resize(), ...); it is not copied, so that no inversion pays
// for a copy unawares.
template <class T>
class ScratchVector : public std::vector<T> {
 public:
  ScratchVector() = default;
  // Takes over the storage of `values` (which may come from take_scratch or not).
  explicit ScratchVector(std::vector<T>&& values) : std::vector<T>(std::move(values)) {}
  // `size` value-initialised elements, as std::vector<T>(size), in storage from the pool.
  static ScratchVector zeroed(std::size_t size) {
    ScratchVector v(take_scratch<T>(size));
    v.resize(size);
    return v;
  }
  // Empty, with room for `capacity` elements.
  static ScratchVector with_capacity(std::size_t capacity) {
    return ScratchVector(take_scratch<T>(capacity));
  }
  ScratchVector(ScratchVector&&) noexcept = default;
  ScratchVector& operator=(ScratchVector&& other) noexcept {
    if (this != &other) {
      give_back_scratch<T>(*this);
      std::vector<T>::operator=(std::move(other));
    }
    return *this;
  }
  ~ScratchVector() { give_back_scratch<T>(*this); }
};

}  // namespace ctol
