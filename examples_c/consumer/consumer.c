/* The smallest program against an installed windsph: a flat heightmap, one
 * step, one sample. Built by the install test with pkg-config and with
 * find_package(windsph). */
#include <windsph.h>
#include <stdio.h>

int main(void) {
  WsphConfig cfg;
  WsphDomain *d = NULL;
  WsphSample s;
  const float flat[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  const float wind[3] = {8.0f, 0.0f, 0.0f};
  const double at[3] = {0.0, 0.0, 50.0};
  wsph_config_default(&cfg);
  cfg.half_extent_x_m = cfg.half_extent_y_m = 100.0;
  cfg.height_m = 100.0;
  if (wsph_domain_create(&cfg, &d) != WSPH_OK ||
      wsph_domain_load_heightmap(d, flat, 2, 2, 1000.0, 1000.0, -500.0, -500.0) != WSPH_OK ||
      wsph_domain_set_global_wind(d, wind) != WSPH_OK || wsph_domain_step(d, 0.1) != WSPH_OK ||
      wsph_domain_sample_wind(d, at, &s) != WSPH_OK) {
    char msg[256];
    wsph_last_error_message(msg, sizeof msg);
    fprintf(stderr, "consumer: %s\n", msg);
    wsph_domain_destroy(d);
    return 1;
  }
  printf("windsph %s: wind at 50 m is %.2f m/s east\n", wsph_version(), s.wind_mps[0]);
  wsph_domain_destroy(d);
  return s.wind_mps[0] > 7.0f && s.wind_mps[0] < 9.0f ? 0 : 1;
}
