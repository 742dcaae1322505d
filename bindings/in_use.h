// One bound C++ object serves one python thread at a time: the calls that release the GIL while
// they run would otherwise let a second thread enter the same object and race on its state
// (crashing Bullet, or entering a thread pool twice). The owning thread may enter again (a
// python signal handler run between the chunks of a long Simulator.step reads its state). The
// map is only touched with the GIL held.
#pragma once

#include <stdexcept>
#include <string>
#include <thread>
#include <unordered_map>
#include <utility>

namespace tiltsitter::bindings {

class InUse {
 public:
  // `kind` names the object in the error ("Env", "Simulator", ...).
  InUse(const void* object, const char* kind) : object_(object) {
    auto [it, inserted] = Owners().try_emplace(object, std::this_thread::get_id(), 0);
    if (!inserted && it->second.first != std::this_thread::get_id()) {
      throw std::runtime_error(std::string(kind) + " is in use by another thread: one " + kind +
                               " object serves one thread at a time (make one per thread)");
    }
    ++it->second.second;
  }
  ~InUse() {
    auto it = Owners().find(object_);
    if (--it->second.second == 0) Owners().erase(it);
  }
  InUse(const InUse&) = delete;
  InUse& operator=(const InUse&) = delete;

 private:
  // object -> (owning thread, depth of its guards); one map for every binding file (inline function).
  static std::unordered_map<const void*, std::pair<std::thread::id, int>>& Owners() {
    static std::unordered_map<const void*, std::pair<std::thread::id, int>> owners;
    return owners;
  }
  const void* object_;
};

}  // namespace tiltsitter::bindings
