#include <cstring>
#include <exception>

#include "base/binary_io.h"
#include "base/error.h"
#include "python/core/bindings.h"

namespace {

// Sets a Python exception; bytes of the message that are not UTF-8 (from a
// corrupt file or state) become U+FFFD instead of a decoding error.
void set_error(PyObject* type, const char* message) {
  PyObject* text = PyUnicode_DecodeUTF8(message, static_cast<Py_ssize_t>(std::strlen(message)), "replace");
  PyErr_SetObject(type, text);
  Py_XDECREF(text);
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  using namespace sarad;
  m.doc() = "The C++ core of sarad: the simulator, the vector env, the rule expert and the shield.";
  pybind11::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const MissingFile& e) {
      set_error(PyExc_FileNotFoundError, e.what());
    } catch (const InputError& e) {
      set_error(PyExc_ValueError, e.what());
    } catch (const CorruptData& e) {
      set_error(PyExc_ValueError, e.what());
    } catch (const EnvironmentError& e) {
      set_error(PyExc_OSError, e.what());
    }
  });
  python::bind_env(m);
  python::bind_vector_env(m);
  python::bind_expert(m);
  python::bind_shield(m);
}
