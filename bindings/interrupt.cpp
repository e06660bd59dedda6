#include "interrupt.h"

#include <Python.h>

namespace gfxcore::py {

CancelToken::Poll signal_poll() {
  static const unsigned long main_thread =
      nb::cast<unsigned long>(nb::module_::import_("threading").attr("main_thread")().attr("ident"));
  if (PyThread_get_thread_ident() != main_thread) return {};
  return [] {
    nb::gil_scoped_acquire acquire;
    return PyErr_CheckSignals() != 0;
  };
}

}  // namespace gfxcore::py
