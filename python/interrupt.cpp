// Interrupts: a KeyboardInterrupt or SystemExit raised in a Python controller, or the exception
// of a signal (Ctrl-C) that arrives while the core runs, is kept; every run and board in progress
// stops within about a cell (a Python controller refuses its next call, a board starts no cell
// after the cells in flight), and the call that started the core raises it once the core has
// stopped.
#include <atomic>
#include <chrono>
#include <exception>
#include <future>
#include <utility>

#include "bindings.hpp"

namespace ctol::python {
namespace {

struct Interrupts {
  std::atomic<bool> pending{false};     // kept and not yet raised
  std::atomic<unsigned long> count{0};  // kept so far in this process
  std::atomic<int> running{0};          // calls of run_interruptibly in progress
  py::object type, value, trace;        // the first one pending (touched with the GIL)
};

// Lives as long as the process (its Python objects are never released after the interpreter).
Interrupts& interrupts() {
  static auto* kept = new Interrupts();
  return *kept;
}

// Keeps an interrupt (with the GIL): the first one pending, counting every one.
void keep(py::object type, py::object value, py::object trace) {
  Interrupts& kept = interrupts();
  if (!kept.pending) {
    kept.type = std::move(type);
    kept.value = std::move(value);
    kept.trace = std::move(trace);
    kept.pending = true;
  }
  ++kept.count;
}

// Keeps the Python error set now (with the GIL) and clears it.
void keep_current_error() {
  PyObject *type = nullptr, *value = nullptr, *trace = nullptr;
  PyErr_Fetch(&type, &value, &trace);
  keep(py::reinterpret_steal<py::object>(type), py::reinterpret_steal<py::object>(value),
       py::reinterpret_steal<py::object>(trace));
}

// Raises the interrupt kept (a KeyboardInterrupt when another call has raised it already).
[[noreturn]] void raise_interrupt() {
  Interrupts& kept = interrupts();
  if (kept.pending) {
    PyErr_Restore(kept.type.release().ptr(), kept.value.release().ptr(),
                  kept.trace.release().ptr());
    kept.pending = false;
  } else {
    PyErr_SetNone(PyExc_KeyboardInterrupt);
  }
  throw py::error_already_set();
}

}  // namespace

bool is_interrupt(const py::error_already_set& e) {
  return !e.matches(PyExc_Exception);
}

bool keep_interrupt(const py::error_already_set& e) {
  if (interrupts().running == 0) return false;
  keep(e.type(), e.value(), e.trace());
  return true;
}

bool interrupt_pending() {
  return interrupts().pending;
}

unsigned long interrupts_so_far() {
  return interrupts().count;
}

void run_interruptibly(const std::function<void()>& work) {
  struct Running {  // counted while the work runs, however this call ends
    Running() { ++interrupts().running; }
    ~Running() { --interrupts().running; }
  };
  // A call that begins while an interrupt is pending stops with it.
  const unsigned long before = interrupts().count - (interrupts().pending ? 1 : 0);
  std::exception_ptr failure;
  {
    const Running running;
    const py::gil_scoped_release release;
    std::future<void> done = std::async(std::launch::async, work);
    while (done.wait_for(std::chrono::milliseconds(20)) != std::future_status::ready) {
      if (interrupts().count != before) continue;  // stopping already
      const py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) keep_current_error();
    }
    try {
      done.get();
    } catch (...) {
      failure = std::current_exception();
    }
  }
  if (interrupts().count != before) raise_interrupt();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace ctol::python
