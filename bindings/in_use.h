// One bound C++ object serves one python thread at a time: the calls that release the GIL while
// they run would otherwise let a second thread enter the same object and race on its state
// (crashing Bullet, or entering a thread pool twice). The set is only touched with the GIL held.
#pragma once

#include <stdexcept>
#include <string>
#include <unordered_set>

namespace tiltsitter::bindings {

class InUse {
 public:
  // `kind` names the object in the error ("Env", "Simulator", ...).
  InUse(const void* object, const char* kind) : object_(object) {
    if (!Busy().insert(object).second) {
      throw std::runtime_error(std::string(kind) + " is in use by another thread: one " + kind +
                               " object serves one thread at a time (make one per thread)");
    }
  }
  ~InUse() { Busy().erase(object_); }
  InUse(const InUse&) = delete;
  InUse& operator=(const InUse&) = delete;

 private:
  static std::unordered_set<const void*>& Busy() {
    static std::unordered_set<const void*> busy;  // shared by every binding file (inline function)
    return busy;
  }
  const void* object_;
};

}  // namespace tiltsitter::bindings
