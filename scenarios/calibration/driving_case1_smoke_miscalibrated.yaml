name: driving_case1_smoke_miscalibrated
description: >
  driving_case1_smoke handed a miscalibrated rig: every camera's time offset off by 5-20 ms
  and its extrinsics off by 1 deg and 1 cm (seeded directions). The images are rendered with
  the exact rig; the calibration beside mav0/ is the perturbed one (truth/ holds the exact one).
extends: ../driving_case1_smoke.yaml
calibration_error:
  timeshift_ms: [5, -10, 15, 20]
  rotation_deg: [1, 1, 1, 1]
  translation_mm: [10, 10, 10, 10]
  seed: 1
