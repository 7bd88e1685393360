#include "run/interrupt.hpp"

#include <cstring>

#include <unistd.h>

namespace gs::run {
namespace {

volatile std::sig_atomic_t g_signal = 0;
const char* g_notice = "";

extern "C" void on_interrupt(int sig) {
  g_signal = sig;
  // both signals back to their default action (SA_RESETHAND resets only the one delivered)
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  sigaction(SIGINT, &dfl, nullptr);
  sigaction(SIGTERM, &dfl, nullptr);
  [[maybe_unused]] const auto written = write(STDERR_FILENO, g_notice, std::strlen(g_notice));
}

}  // namespace

const volatile std::sig_atomic_t* stop_on_interrupt(const char* notice) {
  g_notice = notice;
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sa.sa_flags = 0;  // no SA_RESTART: a blocking call returns EINTR
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  return &g_signal;
}

}  // namespace gs::run
