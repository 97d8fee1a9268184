#include "scratch_buffers.hpp"

#include <type_traits>

namespace ctol {

namespace {

template <class T>
struct TypedPool {
  std::vector<std::vector<T>> buffers;  // empty, each with its capacity

  // The smallest buffer of at least `capacity` elements and at most twice that (a result kept
  // long, a preview window say, would otherwise hold storage it does not need), or
  // buffers.size().
  std::size_t best_fit(std::size_t capacity) const {
    std::size_t best = buffers.size();
    for (std::size_t i = 0; i < buffers.size(); ++i) {
      const std::size_t c = buffers[i].capacity();
      if (c >= capacity && c / 2 <= capacity &&
          (best == buffers.size() || c < buffers[best].capacity()))
        best = i;
    }
    return best;
  }
  std::vector<T> remove(std::size_t i) {
    std::vector<T> taken = std::move(buffers[i]);
    buffers[i] = std::move(buffers.back());
    buffers.pop_back();
    return taken;
  }
};

struct Pool {
  TypedPool<double> doubles;
  TypedPool<int> ints;
  std::size_t bytes = 0;
  ~Pool();

  template <class T>
  TypedPool<T>& of() {
    if constexpr (std::is_same_v<T, double>) {
      return doubles;
    } else {
      return ints;
    }
  }
  std::size_t buffers() const { return doubles.buffers.size() + ints.buffers.size(); }
  // The smallest buffer of either type (none: bytes = 0).
  struct Smallest {
    bool is_double = true;
    std::size_t index = 0, bytes = 0;
  };
  Smallest smallest() const {
    Smallest s;
    for (std::size_t i = 0; i < doubles.buffers.size(); ++i) {
      const std::size_t b = doubles.buffers[i].capacity() * sizeof(double);
      if (s.bytes == 0 || b < s.bytes) s = {true, i, b};
    }
    for (std::size_t i = 0; i < ints.buffers.size(); ++i) {
      const std::size_t b = ints.buffers[i].capacity() * sizeof(int);
      if (s.bytes == 0 || b < s.bytes) s = {false, i, b};
    }
    return s;
  }
  void free(const Smallest& s) {
    if (s.is_double) {
      doubles.remove(s.index);
    } else {
      ints.remove(s.index);
    }
    bytes -= s.bytes;
  }
};

// Set when this thread's pool is destroyed (at thread exit): a ScratchVector destroyed after it,
// in a static object of the main thread say, frees its storage instead. Constant-initialised,
// so it can be read at any time.
thread_local bool pool_destroyed = false;

Pool::~Pool() {
  pool_destroyed = true;
}

Pool* this_thread_pool() {
  if (pool_destroyed) return nullptr;
  thread_local Pool pool;
  return &pool;
}

}  // namespace

template <class T>
std::vector<T> take_scratch(std::size_t capacity) {
  Pool* pool = capacity >= scratch_smallest_kept ? this_thread_pool() : nullptr;
  if (pool != nullptr) {
    TypedPool<T>& typed = pool->of<T>();
    const std::size_t best = typed.best_fit(capacity);
    if (best < typed.buffers.size()) {
      pool->bytes -= typed.buffers[best].capacity() * sizeof(T);
      return typed.remove(best);
    }
  }
  std::vector<T> values;
  values.reserve(capacity);
  return values;
}

template <class T>
void give_back_scratch(std::vector<T>& values) {
  std::vector<T> storage = std::move(values);
  values.clear();  // a moved-from vector is valid but unspecified: make it empty
  storage.clear();
  const std::size_t bytes = storage.capacity() * sizeof(T);
  if (storage.capacity() < scratch_smallest_kept || bytes > scratch_kept_bytes) return;
  Pool* pool = this_thread_pool();
  if (pool == nullptr) return;
  // Room for it, freeing smaller buffers first (the larger ones serve any inversion); if every
  // buffer kept is at least as large, it is the one freed.
  while (pool->buffers() >= scratch_kept_buffers || pool->bytes + bytes > scratch_kept_bytes) {
    const Pool::Smallest smallest = pool->smallest();
    if (smallest.bytes == 0 || smallest.bytes >= bytes) return;
    pool->free(smallest);
  }
  pool->of<T>().buffers.push_back(std::move(storage));
  pool->bytes += bytes;
}

ScratchPoolContents scratch_pool_contents() {
  const Pool* pool = this_thread_pool();
  if (pool == nullptr) return {};
  return {pool->buffers(), pool->bytes};
}

template std::vector<double> take_scratch<double>(std::size_t);
template std::vector<int> take_scratch<int>(std::size_t);
template void give_back_scratch<double>(std::vector<double>&);
template void give_back_scratch<int>(std::vector<int>&);

}  // namespace ctol
