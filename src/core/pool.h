// ppc core: a pool for the arrangement's DCEL records (vertices,
// halfedges, faces, connected components of boundaries).
//
// glibc gives every record a chunk of its size plus 8 bytes, rounded up to
// 16: 64 bytes for a 48-byte vertex, 96 for an 80-byte halfedge, and a
// build frees them one by one (seconds at a million parcels). The pool
// carves records of one size from 1 MiB blocks, keeps freed records on a
// list per size for reuse, and returns the blocks when it is destroyed:
// after the arrangement, which is a member declared after it (model.h).
//
// The allocator is stateful: it carries the pool it came from, so that a
// record goes back to its own pool whichever thread destroys the model.
// CGAL's DCEL default-constructs its allocators, so the model names its
// pool in RecordPool::current() while its arrangement is constructed
// (PoolScope); an allocator made without a current pool uses new/delete.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

// Under AddressSanitizer the records go to new/delete, so that a stale
// handle to a removed record is still caught; the pool itself is tested on
// its own (unit test Pool.*).
#if defined(__SANITIZE_ADDRESS__)
#define PPC_POOL_RECORDS 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define PPC_POOL_RECORDS 0
#endif
#endif
#ifndef PPC_POOL_RECORDS
#define PPC_POOL_RECORDS 1
#endif

namespace ppc {

class RecordPool {
 public:
  static constexpr size_t kMaxRecord = 256;  // bytes; larger ones use new
  static constexpr size_t kBlock = size_t(1) << 20;

  RecordPool() = default;
  RecordPool(const RecordPool&) = delete;
  RecordPool& operator=(const RecordPool&) = delete;
  ~RecordPool() {
    for (void* b : blocks_) ::operator delete(b);
  }

  // size: a multiple of 8, at most kMaxRecord
  void* allocate(size_t size) {
    void*& head = free_[size / 8];
    if (head != nullptr) {
      void* p = head;
      head = *static_cast<void**>(p);
      return p;
    }
    if (left_ < size) {
      blocks_.reserve(blocks_.size() + 1);  // (so that push_back cannot throw after new)
      char* b = static_cast<char*>(::operator new(kBlock));
      blocks_.push_back(b);
      cur_ = b;
      left_ = kBlock;
    }
    void* p = cur_;
    cur_ += size;
    left_ -= size;
    return p;
  }
  void deallocate(void* p, size_t size) noexcept {
    *static_cast<void**>(p) = free_[size / 8];
    free_[size / 8] = p;
  }
  size_t blocks() const { return blocks_.size(); }

  // The pool that allocators made now draw from (null: new/delete).
  static RecordPool*& current() {
    static thread_local RecordPool* pool = nullptr;
    return pool;
  }

 private:
  std::vector<void*> blocks_;
  char* cur_ = nullptr;
  size_t left_ = 0;
  void* free_[kMaxRecord / 8 + 1] = {};
};

// Names a pool as current for the lifetime of the scope object (a member
// of the model, declared between its pool and its arrangement, and one
// after the arrangement that ends it).
struct PoolScope {
  explicit PoolScope(RecordPool* p) : prev(RecordPool::current()) { RecordPool::current() = p; }
  RecordPool* prev;
};
struct PoolScopeEnd {
  explicit PoolScopeEnd(const PoolScope& s) { RecordPool::current() = s.prev; }
};

template <class T>
class PoolAllocator {
 public:
  using value_type = T;
  PoolAllocator() noexcept : pool_(RecordPool::current()) {}
  template <class U>
  PoolAllocator(const PoolAllocator<U>& o) noexcept : pool_(o.pool()) {}

  T* allocate(size_t n) {
    if (kPooled && pool_ != nullptr && n == 1) return static_cast<T*>(pool_->allocate(kSize));
    return static_cast<T*>(::operator new(n * sizeof(T)));
  }
  void deallocate(T* p, size_t n) noexcept {
    if (kPooled && pool_ != nullptr && n == 1)
      pool_->deallocate(p, kSize);
    else
      ::operator delete(p);
  }
  RecordPool* pool() const noexcept { return pool_; }

  template <class U>
  bool operator==(const PoolAllocator<U>& o) const noexcept {
    return pool_ == o.pool();
  }
  template <class U>
  bool operator!=(const PoolAllocator<U>& o) const noexcept {
    return pool_ != o.pool();
  }

 private:
  static constexpr size_t kSize = (sizeof(T) + 7) / 8 * 8;
  // records that hold the free list's link, fit a size class and need no
  // more than the blocks' 8-byte alignment
  static constexpr bool kPooled =
      PPC_POOL_RECORDS && sizeof(T) >= sizeof(void*) && kSize <= RecordPool::kMaxRecord && alignof(T) <= 8;
  RecordPool* pool_;
};

}  // namespace ppc
