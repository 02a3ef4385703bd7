// Process- and thread-level ODE set-up, in one place.
#pragma once

#include <stdexcept>

namespace devcomp {

// ODE reported an error it considers fatal (dError / dDebug). The default
// handlers abort the process; ours throw this instead so one bad simulation
// becomes a fault, not a crash.
struct OdeError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Initialises ODE once per process and its per-thread data once per thread.
// Cheap after the first call on a thread; every Robot calls it.
void ensure_ode_for_this_thread();

}  // namespace devcomp
