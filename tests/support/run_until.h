#pragma once
// Feeds a stream to the system up to an IMU stamp, then finishes it: the tests that need only
// the first seconds of a dataset (RunVio goes to the end).

#include <cstdint>

#include "mfvins/system/vio_system.h"

namespace mfvins::test {

inline void RunVioUntil(SensorStream& stream, VioSystem& vio, int64_t end_ns) {
  while (auto e = stream.Next()) {
    if (e->type == SensorEvent::Type::kImu) {
      if (e->imu.t_ns > end_ns) break;
      vio.AddImu(e->imu);
    } else {
      vio.AddFrame(e->frame);
    }
  }
  vio.Finish();
}

}  // namespace mfvins::test
