#include "vrl/core/portable_math.h"

#if defined(__x86_64__)
#include <emmintrin.h>
#endif
#include <sleef.h>

namespace vrl::core {

double portable_sin(double x) { return Sleef_cinz_sind1_u10purec(x); }
double portable_cos(double x) { return Sleef_cinz_cosd1_u10purec(x); }
double portable_atan(double x) { return Sleef_cinz_atand1_u10purec(x); }
double portable_atan2(double y, double x) { return Sleef_cinz_atan2d1_u10purec(y, x); }
double portable_acos(double x) { return Sleef_cinz_acosd1_u10purec(x); }
double portable_log(double x) { return Sleef_cinz_logd1_u10purec(x); }
double portable_tanh(double x) { return Sleef_cinz_tanhd1_u10purec(x); }

// SSE2 is in every x86-64 CPU, so these need no dispatch; SLEEF's cinz functions give every
// lane the bits of the scalar pure-C one (its "consistent" variants)
#if defined(__x86_64__)
std::array<double, 2> portable_sin2(double a, double b) {
  std::array<double, 2> out;
  _mm_storeu_pd(out.data(), Sleef_cinz_sind2_u10sse2(_mm_set_pd(b, a)));
  return out;
}
std::array<double, 2> portable_cos2(double a, double b) {
  std::array<double, 2> out;
  _mm_storeu_pd(out.data(), Sleef_cinz_cosd2_u10sse2(_mm_set_pd(b, a)));
  return out;
}
std::array<double, 2> portable_atan2_2(double y0, double x0, double y1, double x1) {
  std::array<double, 2> out;
  _mm_storeu_pd(out.data(), Sleef_cinz_atan2d2_u10sse2(_mm_set_pd(y1, y0), _mm_set_pd(x1, x0)));
  return out;
}
#else
std::array<double, 2> portable_sin2(double a, double b) { return {portable_sin(a), portable_sin(b)}; }
std::array<double, 2> portable_cos2(double a, double b) { return {portable_cos(a), portable_cos(b)}; }
std::array<double, 2> portable_atan2_2(double y0, double x0, double y1, double x1) {
  return {portable_atan2(y0, x0), portable_atan2(y1, x1)};
}
#endif

}  // namespace vrl::core
