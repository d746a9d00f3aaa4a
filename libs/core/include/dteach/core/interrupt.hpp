#pragma once
/// Cleanup on interruption: an output is whole or absent even when the run is killed by
/// SIGINT (Ctrl-C), SIGTERM or SIGHUP. AtomicOutput and OutputSet register their temporaries
/// here; the handler removes them and ends the process by the same signal.
#include <signal.h>

#include <filesystem>

namespace dteach {

/// Installs handlers for SIGINT, SIGTERM and SIGHUP that remove every registered temporary (files
/// first, then the directories an OutputSet created, if empty) and then re-raise the signal with
/// its default action, so the exit status still says which signal ended the run. Meant for
/// programs (the dteach CLI calls it first thing); a library user keeps its own signal policy
/// unless it calls this. Idempotent.
void remove_temporaries_on_signal();

namespace detail {
/// Records `path` for removal on a signal; returns a slot for unregister_temporary, or -1 when
/// the table is full (the path is then only removed by its owner, as without a signal).
int register_temporary(const std::filesystem::path& path) noexcept;
/// Forgets a slot (the owner committed or removed the path itself). -1 is ignored.
void unregister_temporary(int slot) noexcept;

/// Holds SIGINT, SIGTERM and SIGHUP back on this thread while alive: an output set's renames run
/// whole (a signal arriving meanwhile is delivered when it ends, with nothing left to remove).
class SignalBlock {
 public:
  SignalBlock() noexcept;
  ~SignalBlock();
  SignalBlock(const SignalBlock&) = delete;
  SignalBlock& operator=(const SignalBlock&) = delete;

 private:
  sigset_t old_;
};
}  // namespace detail

}  // namespace dteach
