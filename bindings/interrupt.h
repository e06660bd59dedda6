// Long calls from Python: run with the GIL released and a CancelToken (gfxcore/threads.h)
// whose poll, on the main thread (the only one Python delivers signals to), takes the GIL
// briefly and runs PyErr_CheckSignals. Ctrl-C then stops the call between chunks of work,
// and KeyboardInterrupt (or whatever the signal handler raised) is raised once it returns.
#pragma once

#include <nanobind/nanobind.h>

#include <gfxcore/threads.h>

#include <type_traits>

namespace gfxcore::py {

namespace nb = nanobind;

// The poll for the calling thread: checks for signals on the main thread, none elsewhere.
CancelToken::Poll signal_poll();

// Calls f(const CancelToken*) without the GIL; the caller holds it. Every call that may
// wait on an object's lock goes through here or another GIL release: a call waiting with
// the GIL would block a main-thread call that holds the lock and polls for signals.
template <class F>
auto interruptible(F&& f) {
  CancelToken token(signal_poll());
  using R = decltype(f(&token));
  try {
    if constexpr (std::is_void_v<R>) {
      {
        nb::gil_scoped_release release;
        f(&token);
      }
      // A signal that came after the last poll is this call's too, not the next bytecode's.
      if (PyErr_Occurred() || PyErr_CheckSignals() != 0) throw nb::python_error();
    } else {
      R result = [&] {
        nb::gil_scoped_release release;
        return f(&token);
      }();
      if (PyErr_Occurred() || PyErr_CheckSignals() != 0) throw nb::python_error();
      return result;
    }
  } catch (const Cancelled& e) {
    if (!PyErr_Occurred()) PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
    throw nb::python_error();
  }
}

// Calls f() without the GIL: for short calls that may wait on an object's lock.
template <class F>
auto without_gil(F&& f) {
  nb::gil_scoped_release release;
  return f();
}

}  // namespace gfxcore::py
