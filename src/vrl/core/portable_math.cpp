#include "vrl/core/portable_math.h"

#include <sleef.h>

namespace vrl::core {

double portable_sin(double x) { return Sleef_cinz_sind1_u10purec(x); }
double portable_cos(double x) { return Sleef_cinz_cosd1_u10purec(x); }
double portable_atan(double x) { return Sleef_cinz_atand1_u10purec(x); }
double portable_atan2(double y, double x) { return Sleef_cinz_atan2d1_u10purec(y, x); }
double portable_acos(double x) { return Sleef_cinz_acosd1_u10purec(x); }
double portable_log(double x) { return Sleef_cinz_logd1_u10purec(x); }
double portable_tanh(double x) { return Sleef_cinz_tanhd1_u10purec(x); }

}  // namespace vrl::core
