#pragma once
// Fixed-capacity ring buffer used by the device stand-ins: storage is allocated once at
// construction and a full buffer overwrites its oldest element, like a device FIFO.

#include <cstddef>
#include <vector>

#include "vrl/core/check.h"

namespace vrl::devices {

/// A FIFO of at most capacity() elements; push() on a full buffer drops the oldest one.
template <class T>
class RingBuffer {
 public:
  explicit RingBuffer(std::size_t capacity) : data_(capacity) { VRL_CHECK(capacity > 0); }

  std::size_t capacity() const { return data_.size(); }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  bool full() const { return size_ == data_.size(); }
  void clear() {
    head_ = 0;
    size_ = 0;
  }

  /// Appends `v`; returns false when the oldest element had to be dropped to make room.
  bool push(const T& v) {
    const bool dropped = full();
    data_[(head_ + size_) % data_.size()] = v;
    if (dropped) {
      head_ = (head_ + 1) % data_.size();
    } else {
      ++size_;
    }
    return !dropped;
  }

  /// Element i counted from the oldest (0) to the newest (size() - 1).
  const T& operator[](std::size_t i) const {
    VRL_CHECK(i < size_);
    return data_[(head_ + i) % data_.size()];
  }
  const T& front() const { return (*this)[0]; }
  const T& back() const { return (*this)[size_ - 1]; }

  void pop_front() {
    VRL_CHECK(size_ > 0);
    head_ = (head_ + 1) % data_.size();
    --size_;
  }

 private:
  std::vector<T> data_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

}  // namespace vrl::devices
