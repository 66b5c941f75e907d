#pragma once
/// Lock-free publication of immutable values to real-time readers.

#include <atomic>
#include <cstddef>
#include <memory>
#include <vector>

namespace dyntraj::detail {

/// Writers publish a new `Value`; readers read the latest published one without locks, without
/// allocation and without ever waiting for a writer.
///
/// Storage is a pool of slots, each holding one Value and a count of the readers inside it. A
/// reader announces itself in the current slot, then checks the slot is still current (otherwise
/// it steps out and retries: a writer published in between). A writer fills a slot that is neither
/// current nor occupied, then makes it current. Both handshakes are sequentially consistent: either
/// the reader sees the new current slot, or the writer sees the reader's count (Dekker's pattern),
/// so a writer never overwrites a slot a reader is in. Slots are never freed while the publisher
/// lives, so a reader's pointer always points at a live slot; the pool only grows when every
/// retired slot still has a reader in it (normally two or three slots suffice).
///
/// Thread-safety: `read` from any number of threads concurrently with one `publish` at a time
/// (writers must serialise themselves). `Value`'s destructor and copy run only in `publish`.
template <class Value>
class SnapshotPublisher {
 public:
  explicit SnapshotPublisher(const Value& initial) {
    slots_.push_back(std::make_unique<Slot>());
    slots_.back()->value = initial;
    current_.store(slots_.back().get(), std::memory_order_seq_cst);
  }
  SnapshotPublisher(const SnapshotPublisher&) = delete;
  SnapshotPublisher& operator=(const SnapshotPublisher&) = delete;

  /// Calls `f(const Value&)` on the latest published value and returns its result. Lock-free; `f`
  /// must not call publish. Noexcept when `f` is.
  template <class F>
  decltype(auto) read(F&& f) const noexcept(noexcept(f(std::declval<const Value&>()))) {
    Slot* slot = enter();
    struct Exit {
      Slot* slot;
      ~Exit() { slot->readers.fetch_sub(1, std::memory_order_release); }
    } exit{slot};
    return f(static_cast<const Value&>(slot->value));
  }

  /// Makes `value` the one readers see from now on. Writers only; may allocate (a new slot).
  void publish(const Value& value) {
    Slot* target = free_slot();
    target->value = value;  // no reader is in `target`: it is not current and its count was 0
    current_.store(target, std::memory_order_seq_cst);
  }

  /// The latest published value, for writers (no reader protocol needed: only writers change it).
  [[nodiscard]] const Value& latest() const noexcept {
    return current_.load(std::memory_order_relaxed)->value;
  }

  /// Slots allocated so far (diagnostics: stays small unless readers are preempted inside slots).
  [[nodiscard]] std::size_t slot_count() const noexcept { return slots_.size(); }

 private:
  struct Slot {
    std::atomic<int> readers{0};
    Value value{};
  };

  Slot* enter() const noexcept {
    for (;;) {
      Slot* slot = current_.load(std::memory_order_seq_cst);
      slot->readers.fetch_add(1, std::memory_order_seq_cst);
      if (current_.load(std::memory_order_seq_cst) == slot) return slot;
      slot->readers.fetch_sub(1, std::memory_order_release);  // a writer published meanwhile
    }
  }

  Slot* free_slot() {
    const Slot* current = current_.load(std::memory_order_relaxed);
    for (const auto& slot : slots_)
      if (slot.get() != current && slot->readers.load(std::memory_order_seq_cst) == 0)
        return slot.get();
    slots_.push_back(std::make_unique<Slot>());
    return slots_.back().get();
  }

  std::vector<std::unique_ptr<Slot>> slots_;  ///< writers only; slots never move or die early
  std::atomic<Slot*> current_{nullptr};
};

}  // namespace dyntraj::detail
