#pragma once
// Single-writer buffers that the learner writes without locks or allocation and that other
// threads read at their own pace. Every field is stored in relaxed atomic words, so a reader
// racing the writer sees a torn value only inside a read it then discards (no data race).

#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <memory>
#include <type_traits>
#include <vector>

namespace vrl::viewer {

/// The bits of a trivially copyable value, held in relaxed atomic 64-bit words.
template <class T>
class AtomicWords {
  static_assert(std::is_trivially_copyable_v<T>);

 public:
  static constexpr std::size_t kWords = (sizeof(T) + 7) / 8;

  void store(const T& v) {
    std::array<std::uint64_t, kWords> w{};
    std::memcpy(w.data(), &v, sizeof(T));
    for (std::size_t i = 0; i < kWords; ++i) words_[i].store(w[i], std::memory_order_relaxed);
  }
  T load() const {
    std::array<std::uint64_t, kWords> w{};
    for (std::size_t i = 0; i < kWords; ++i) w[i] = words_[i].load(std::memory_order_relaxed);
    T v;
    std::memcpy(&v, w.data(), sizeof(T));
    return v;
  }

 private:
  std::array<std::atomic<std::uint64_t>, kWords> words_{};
};

/// The latest value of T: the writer never waits, a reader retries while a write is under
/// way and gives up after a few tries (it then keeps what it had).
template <class T>
class SeqSlot {
 public:
  /// Writer side; one writer thread only.
  void write(const T& v) {
    const auto s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    data_.store(v);
    seq_.store(s + 2, std::memory_order_release);
  }

  /// Reader side: true and `out` set when a consistent value was read.
  bool read(T& out, int tries = 64) const {
    for (int i = 0; i < tries; ++i) {
      const auto s1 = seq_.load(std::memory_order_acquire);
      if (s1 & 1U) continue;
      const T v = data_.load();
      std::atomic_thread_fence(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) == s1) {
        out = v;
        return true;
      }
    }
    return false;
  }

  /// How many writes have completed.
  std::uint64_t version() const { return seq_.load(std::memory_order_acquire) / 2; }

 private:
  std::atomic<std::uint64_t> seq_{0};
  AtomicWords<T> data_;
};

/// The newest `capacity` values pushed, numbered from 0 as they arrive. The writer overwrites
/// the oldest; a reader asks for everything after the number it saw last and learns which
/// values it missed.
template <class T>
class Ring {
 public:
  explicit Ring(std::size_t capacity) : slots_(capacity) {}

  std::size_t capacity() const { return slots_.size(); }

  /// Writer side; one writer thread only. Never allocates.
  void push(const T& v) {
    const auto h = head_.load(std::memory_order_relaxed);
    // mark the slot's old value stale before overwriting it
    head_stale_.store(h + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    slots_[h % slots_.size()].store(v);
    head_.store(h + 1, std::memory_order_release);
  }

  /// Number of values pushed so far.
  std::uint64_t pushed() const { return head_.load(std::memory_order_acquire); }

  /// Appends to `out` the values numbered [from, pushed()), newest `max` at most, that are
  /// still held; returns the number one past the newest copied (the next `from`).
  /// `*skipped` is set to how many values after `from` were lost or left out.
  std::uint64_t read_since(std::uint64_t from, std::size_t max, std::vector<T>& out,
                           std::uint64_t* skipped = nullptr) const {
    const std::uint64_t h = head_.load(std::memory_order_acquire);
    const std::size_t n = slots_.size();
    // keep one slot of margin: the writer may be overwriting the oldest right now
    std::uint64_t begin = from;
    if (h > n - 1 && begin < h - (n - 1)) begin = h - (n - 1);
    if (h > max && begin < h - max) begin = h - max;
    if (begin > h) begin = h;
    const std::size_t first = out.size();
    for (std::uint64_t i = begin; i < h; ++i) out.push_back(slots_[i % n].load());
    std::atomic_thread_fence(std::memory_order_acquire);
    // values the writer overwrote while we copied are dropped
    const std::uint64_t stale = head_stale_.load(std::memory_order_relaxed);
    std::uint64_t valid_from = begin;
    if (stale > n && valid_from < stale - n) valid_from = stale - n;
    if (valid_from > begin) {
      const auto drop = static_cast<std::size_t>(std::min<std::uint64_t>(valid_from - begin, h - begin));
      out.erase(out.begin() + static_cast<std::ptrdiff_t>(first),
                out.begin() + static_cast<std::ptrdiff_t>(first + drop));
      begin += drop;
    }
    if (skipped != nullptr) *skipped = begin > from ? begin - from : 0;
    return h;
  }

 private:
  std::vector<AtomicWords<T>> slots_;
  std::atomic<std::uint64_t> head_{0};
  std::atomic<std::uint64_t> head_stale_{0};
};

/// Values appended once each, up to a fixed capacity, readable by any thread while the single
/// writer appends. Once full, further values are counted but not kept.
template <class T>
class AppendLog {
 public:
  explicit AppendLog(std::size_t capacity) : slots_(capacity) {}

  std::size_t capacity() const { return slots_.size(); }

  /// Writer side; one writer thread only. Returns false when the log is full.
  bool append(const T& v) {
    const auto c = count_.load(std::memory_order_relaxed);
    if (c >= slots_.size()) return false;
    slots_[c].store(v);
    count_.store(c + 1, std::memory_order_release);
    return true;
  }

  /// Writer side: forgets every value (a new run in the same panel). Readers notice by the
  /// generation changing and start again.
  void reset() {
    count_.store(0, std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_acq_rel);
    // orders the new generation before any later slot write, for read()'s check
    std::atomic_thread_fence(std::memory_order_release);
  }

  std::uint64_t size() const { return count_.load(std::memory_order_acquire); }
  std::uint64_t generation() const { return generation_.load(std::memory_order_acquire); }

  /// Appends values [from, from + max) that exist to `out` and sets `generation` to the
  /// generation they belong to. Returns false (and appends nothing) when a reset raced the
  /// read; the caller starts again from 0.
  bool read(std::size_t from, std::size_t max, std::vector<T>& out, std::uint64_t& generation) const {
    const auto g1 = generation_.load(std::memory_order_acquire);
    const auto c = static_cast<std::size_t>(count_.load(std::memory_order_acquire));
    const std::size_t first = out.size();
    for (std::size_t i = from; i < c && i - from < max; ++i) out.push_back(slots_[i].load());
    std::atomic_thread_fence(std::memory_order_acquire);
    if (generation_.load(std::memory_order_relaxed) != g1) {
      out.resize(first);
      return false;
    }
    generation = g1;
    return true;
  }

 private:
  std::vector<AtomicWords<T>> slots_;
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::uint64_t> generation_{0};
};

}  // namespace vrl::viewer
