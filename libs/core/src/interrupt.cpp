#include "dteach/core/interrupt.hpp"

#include <unistd.h>

#include <array>
#include <atomic>
#include <csignal>
#include <cstdlib>
#include <cstring>

namespace dteach {

namespace {
// Paths are C strings owned by the table: the handler may only use async-signal-safe calls
// (unlink, rmdir, signal, raise), so it reads plain pointers, never std::filesystem.
constexpr std::size_t kSlots = 512;
std::array<std::atomic<char*>, kSlots> g_slots{};

extern "C" void remove_and_reraise(int sig) {
  // Files first, then directories (rmdir only removes them once their files are gone).
  for (auto& slot : g_slots) {
    if (char* p = slot.load(std::memory_order_acquire)) ::unlink(p);
  }
  for (auto& slot : g_slots) {
    if (char* p = slot.load(std::memory_order_acquire)) ::rmdir(p);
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
  sigaddset(&sa.sa_mask, SIGINT);
  sigaddset(&sa.sa_mask, SIGTERM);
  sigaddset(&sa.sa_mask, SIGHUP);
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &sa, nullptr);
}

namespace detail {

int register_temporary(const std::filesystem::path& path) noexcept {
  char* copy = ::strdup(path.c_str());
  if (copy == nullptr) return -1;
  for (std::size_t i = 0; i < kSlots; ++i) {
    char* expected = nullptr;
    if (g_slots[i].compare_exchange_strong(expected, copy, std::memory_order_acq_rel)) {
      return static_cast<int>(i);
    }
  }
  std::free(copy);
  return -1;
}

void unregister_temporary(int slot) noexcept {
  if (slot < 0 || static_cast<std::size_t>(slot) >= kSlots) return;
  std::free(g_slots[static_cast<std::size_t>(slot)].exchange(nullptr, std::memory_order_acq_rel));
}

}  // namespace detail
}  // namespace dteach
