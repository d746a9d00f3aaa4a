#include "dteach/core/interrupt.hpp"

#include <limits.h>
#include <pthread.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <csignal>
#include <cstring>

namespace dteach {

namespace {
// The handler may only use async-signal-safe calls (unlink, rmdir, signal, raise), so paths are
// kept as C strings in fixed slots: nothing is allocated or freed, and a path being forgotten by
// another thread while the handler reads it is at worst stale, never freed memory.
constexpr std::size_t kSlots = 256;
enum SlotState : int { kFree = 0, kFilling = 1, kReady = 2 };
struct Slot {
  std::atomic<int> state{kFree};
  std::array<char, PATH_MAX> path{};
};
std::array<Slot, kSlots> g_slots;
constexpr std::array<int, 3> kSignals = {SIGINT, SIGTERM, SIGHUP};

extern "C" void remove_and_reraise(int sig) {
  // Files first, then directories (rmdir only removes them once their files are gone).
  for (Slot& s : g_slots) {
    if (s.state.load(std::memory_order_acquire) == kReady) ::unlink(s.path.data());
  }
  for (Slot& s : g_slots) {
    if (s.state.load(std::memory_order_acquire) == kReady) ::rmdir(s.path.data());
  }
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}
}  // namespace

void remove_temporaries_on_signal() {
  struct sigaction sa {};
  sa.sa_handler = remove_and_reraise;
  sigemptyset(&sa.sa_mask);
  // A second signal during the cleanup would end the process before it finishes.
  for (const int sig : kSignals) sigaddset(&sa.sa_mask, sig);
  for (const int sig : kSignals) {
    struct sigaction old {};
    // A signal the caller ignores (nohup, a background job) stays ignored.
    if (sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    sigaction(sig, &sa, nullptr);
  }
}

namespace detail {

int register_temporary(const std::filesystem::path& path) noexcept {
  const std::string& p = path.native();
  if (p.size() >= PATH_MAX) return -1;
  for (std::size_t i = 0; i < kSlots; ++i) {
    int expected = kFree;
    if (g_slots[i].state.compare_exchange_strong(expected, kFilling, std::memory_order_acq_rel)) {
      std::memcpy(g_slots[i].path.data(), p.c_str(), p.size() + 1);
      g_slots[i].state.store(kReady, std::memory_order_release);
      return static_cast<int>(i);
    }
  }
  return -1;
}

void unregister_temporary(int slot) noexcept {
  if (slot < 0 || static_cast<std::size_t>(slot) >= kSlots) return;
  g_slots[static_cast<std::size_t>(slot)].state.store(kFree, std::memory_order_release);
}

SignalBlock::SignalBlock() noexcept {
  sigset_t set;
  sigemptyset(&set);
  for (const int sig : kSignals) sigaddset(&set, sig);
  pthread_sigmask(SIG_BLOCK, &set, &old_);
}

SignalBlock::~SignalBlock() { pthread_sigmask(SIG_SETMASK, &old_, nullptr); }

}  // namespace detail
}  // namespace dteach
