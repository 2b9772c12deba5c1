name: rotational_square_smoke_miscalibrated
description: >
  rotational_square_smoke handed a miscalibrated rig: time offsets off by 5-20 ms, extrinsics
  by 1 deg and 1 cm per camera. Turning in place at up to 1.5 rad/s makes a time offset cost
  far more than on a straight drive.
extends: ../rotational_square_smoke.yaml
calibration_error:
  timeshift_ms: [5, -10, 15, 20]
  rotation_deg: [1, 1, 1, 1]
  translation_mm: [10, 10, 10, 10]
  seed: 1
