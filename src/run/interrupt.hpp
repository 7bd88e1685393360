#pragma once
// SIGINT and SIGTERM as a request to stop cleanly (a run at its next check, with a checkpoint; a campaign by
// passing the signal to its runs and waiting for them), for the CLI's `run` and `campaign`.
#include <csignal>

namespace gs::run {

// Installs the handlers and returns the flag they set to the signal's number (0 until one comes). `notice`
// (static text) is written to stderr when the first signal comes; the handlers then give the signals back their
// default action, so that a second one (of either) ends the process at once. Blocking calls return EINTR at
// the signal rather than resume. A signal handler can reach only static storage: the flag is this process's one.
const volatile std::sig_atomic_t* stop_on_interrupt(const char* notice);

}  // namespace gs::run
