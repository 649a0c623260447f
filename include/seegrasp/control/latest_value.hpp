#pragma once
// A wait-free "latest value" mailbox between one writer and one reader (a triple buffer): the
// 25 Hz controller thread publishes commands, the 1 kHz real-time loop reads the newest one.
//
// Neither side ever waits for the other, blocks, retries, or allocates: publish() is a copy and
// one atomic exchange, read() one atomic load and, when something new arrived, one exchange. The
// reader always gets a complete value (never half of an old and half of a new one) and never an
// older value than one it already read. Values the reader did not get to are dropped, which is
// what a controller wants.
//
// Threading: exactly one thread calls publish() and exactly one (possibly another) calls read();
// a second reader or writer needs its own mailbox.
#include <atomic>
#include <type_traits>

namespace seegrasp::control {

template <typename T>
class LatestValue {
  // A value owning heap memory would allocate or free in the real-time path when copied.
  static_assert(std::is_copy_assignable_v<T> && std::is_trivially_destructible_v<T>,
                "LatestValue holds plain values (no owned heap memory)");

 public:
  explicit LatestValue(const T& initial = T{}) {
    for (Slot& slot : slots_) slot.value = initial;
  }
  LatestValue(const LatestValue&) = delete;
  LatestValue& operator=(const LatestValue&) = delete;

  // Writer: makes `value` the newest one.
  void publish(const T& value) {
    slots_[back_].value = value;
    // Hand the written slot over as the middle one and take the old middle to write next time.
    // Release: the reader that takes this slot sees the whole value.
    back_ = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel) & kIndex;
  }

  // Reader: the newest value published so far (the initial value before any). The reference
  // stays valid and unchanged until this reader's next read().
  const T& read() {
    if (middle_.load(std::memory_order_relaxed) & kFresh) {
      // Acquire: see the writer's slot; release: the writer may reuse our old slot only after
      // we are done reading it.
      front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kIndex;
    }
    return slots_[front_].value;
  }

 private:
  static constexpr unsigned kIndex = 3u;
  static constexpr unsigned kFresh = 4u;

  // Each slot on its own cache line, so the reader and the writer do not false-share.
  struct alignas(64) Slot {
    T value;
  };
  Slot slots_[3];
  alignas(64) std::atomic<unsigned> middle_{1u};
  alignas(64) unsigned back_ = 0u;   // the writer's slot
  alignas(64) unsigned front_ = 2u;  // the reader's slot
};

}  // namespace seegrasp::control
