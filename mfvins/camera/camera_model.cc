#include "mfvins/camera/camera_model.h"

#include <cmath>

namespace mfvins {

double IncidenceAngle(const Vec3& p_c) { return std::atan2(p_c.head<2>().norm(), p_c.z()); }

}  // namespace mfvins
