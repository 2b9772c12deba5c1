name: driving_case1_smoke_extrinsics
description: >
  driving_case1_smoke with only the extrinsics miscalibrated (1 deg and 1 cm per camera,
  seeded directions), the time offsets exact: what the extrinsics alone cost.
extends: ../driving_case1_smoke.yaml
calibration_error:
  rotation_deg: [1, 1, 1, 1]
  translation_mm: [10, 10, 10, 10]
  seed: 1
