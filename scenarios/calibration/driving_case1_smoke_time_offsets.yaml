name: driving_case1_smoke_time_offsets
description: >
  driving_case1_smoke with only the cameras' time offsets miscalibrated (5-20 ms), the
  extrinsics exact: what the offsets alone cost.
extends: ../driving_case1_smoke.yaml
calibration_error:
  timeshift_ms: [5, -10, 15, 20]
