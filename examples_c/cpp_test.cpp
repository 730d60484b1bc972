// The header compiles as C++ with -Wall -Wextra -Werror -pedantic, and the
// library links and answers from a C++ translation unit.
#include "windsph.h"

#include <cstdio>
#include <cstring>

int main() {
  WsphConfig cfg;
  wsph_config_default(&cfg);
  cfg.particle_spacing_m = -1.0;
  WsphDomain *d = nullptr;
  WsphStatus s = wsph_domain_create(&cfg, &d);
  char msg[256];
  wsph_last_error_message(msg, sizeof msg);
  if (s != WSPH_ERR_INVALID_ARGUMENT || std::strstr(msg, "particle_spacing_m") == nullptr || d != nullptr) {
    std::fprintf(stderr, "unexpected: %s, %s\n", wsph_status_name(s), msg);
    return 1;
  }
  std::printf("C++: windsph %s, %s\n", wsph_version(), msg);
  return 0;
}
