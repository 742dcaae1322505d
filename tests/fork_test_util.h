// Runs a test body in a child of fork(), for the thread pools' behaviour there.
#pragma once

#include <functional>

#include <sys/wait.h>
#include <unistd.h>

namespace tiltsitter::testing {

// The exit code `body` returns in a child of fork() (3 if it throws; 128 + the signal if the
// child died: SIGALRM after 20 s if it hangs). The child leaves by _exit, running no destructor
// of what it inherited unless `body` does.
inline int InForkedChild(const std::function<int()>& body) {
  const pid_t pid = fork();
  if (pid == 0) {
    alarm(20);
    int code = 3;
    try {
      code = body();
    } catch (...) {
    }
    _exit(code);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace tiltsitter::testing
