#include "devcomp/ode_runtime.hpp"

#include <ode/ode.h>

#include <cstdarg>
#include <cstdio>
#include <mutex>

namespace devcomp {

namespace {

[[noreturn]] void throw_ode_error(int errnum, const char* message, va_list args) {
  char text[512];
  std::vsnprintf(text, sizeof text, message, args);
  char full[600];
  std::snprintf(full, sizeof full, "ODE error %d: %s", errnum, text);
  throw OdeError(full);
}

// ODE's non-fatal messages (e.g. an LCP that did not converge) would flood
// stderr from a batch of thousands of simulations; the state checks after each
// step catch any simulation that actually goes wrong.
void ignore_ode_message(int, const char*, va_list) {}

}  // namespace

void ensure_ode_for_this_thread() {
  static std::once_flag initialised;
  std::call_once(initialised, [] {
    dInitODE2(0);
    // Hazard: these handlers run inside ODE's C++ code. Throwing through it
    // leaves that one world in an undefined state, which the simulation then
    // abandons; the alternative, ODE's default, aborts the whole process.
    dSetErrorHandler(&throw_ode_error);
    dSetDebugHandler(&throw_ode_error);
    dSetMessageHandler(&ignore_ode_message);
  });
  // Per-thread ODE data (collision caches); ODE frees it when the thread exits.
  thread_local bool allocated = false;
  if (!allocated) {
    if (!dAllocateODEDataForThread(dAllocateMaskAll)) throw OdeError("ODE could not allocate thread data");
    allocated = true;
  }
}

}  // namespace devcomp
