name: rotational_square_smoke_time_offsets
description: >
  rotational_square_smoke with only the cameras' time offsets miscalibrated (5-20 ms), the
  extrinsics exact: what the offsets alone cost while turning in place.
extends: ../rotational_square_smoke.yaml
calibration_error:
  timeshift_ms: [5, -10, 15, 20]
